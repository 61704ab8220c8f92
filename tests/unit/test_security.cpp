// Unit tests of DDS Security: teleop::transport::security_files() and
// security_config_xml(), and Cyclone's builtin security plugins with a PKI
// made by deploy/pki/make-pki.sh (skipped when openssl is missing).
//
// Domains (each test its own, so ctest -j runs them side by side):
//   170 (+171)       Secure.TwoIdentitiesExchangeASampleBitExact   over the wire
//   172 (+173, 174)  Secure.UnauthenticatedWriterNeverMatches       over the wire
//   175 (+176, 177)  Secure.IdentityOfAnotherCaIsRejected           over the wire
//   178              Secure.UngrantedTopicEntityCreationRefused
//   179              Secure.ExpiredCertificateFailsParticipantCreation
//   180              Secure.PermissionsSignedByAnotherCaFailParticipantCreation
//   181              Secure.FragmentFirstInAUriListWinsOverTheFilesSecurity
//   (none)           SecurityFiles.*, SecurityConfig.*
// "Over the wire": local domains d, d+1, ... with ExternalDomainId d, so the
// participants (each with its own identity) talk through the loopback UDP
// stack, handshake included. Waits are matched-status waits and waitsets
// with bounded timeouts; a "never matches" check is bounded by a peer that
// does match in the same test (discovery demonstrably works meanwhile).

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <bit>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "loopback.hpp"
#include "temp_dir.hpp"
#include "teleop/transport/security.hpp"
#include "teleop/transport/transport.hpp"

namespace {

using namespace std::chrono_literals;
using teleop::msg::AccelerationCommand;
using teleop::msg::Heartbeat;
using teleop::msg::SensorSample;
namespace tt = teleop::transport;
namespace fs = std::filesystem;
using teleop::test::drain_until;
using teleop::test::TempDir;

constexpr std::int32_t kNotAllowedBySecurity = -13;  // DDS_RETCODE_NOT_ALLOWED_BY_SECURITY

const char* const kFileNames[] = {"identity_ca.pem",          "identities/probe/cert.pem",
                                  "identities/probe/key.pem", "permissions_ca.pem",
                                  "governance.p7s",           "identities/probe/permissions.p7s"};

void write_file(const fs::path& p, const std::string& text, fs::perms perms = fs::perms(0644)) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  fs::permissions(p, perms);
}

// The layout make-pki.sh writes, with placeholder contents: enough for
// security_files(), which only opens and reads.
void fake_pki(const fs::path& dir) {
  for (const char* name : kFileNames) {
    const bool key = std::string(name).ends_with("key.pem");
    write_file(dir / name, std::string("placeholder ") + name + "\n", fs::perms(key ? 0600 : 0644));
  }
}

std::string what_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const tt::TransportError& e) {
    return e.what();
  }
  return "(no TransportError)";
}

// ------------------------------------------------------------- security_files

TEST(SecurityFiles, ReturnsTheAbsolutePathsOfTheLayout) {
  TempDir tmp;
  fake_pki(tmp.path());
  const tt::SecurityFiles f = tt::security_files(tmp.path(), "probe");
  EXPECT_EQ(f.identity_ca, tmp.path() / "identity_ca.pem");
  EXPECT_EQ(f.identity_certificate, tmp.path() / "identities/probe/cert.pem");
  EXPECT_EQ(f.private_key, tmp.path() / "identities/probe/key.pem");
  EXPECT_EQ(f.permissions_ca, tmp.path() / "permissions_ca.pem");
  EXPECT_EQ(f.governance, tmp.path() / "governance.p7s");
  EXPECT_EQ(f.permissions, tmp.path() / "identities/probe/permissions.p7s");

  // A relative directory is resolved against the current directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(tmp.path().parent_path());
  const tt::SecurityFiles rel = tt::security_files(tmp.path().filename(), "probe");
  fs::current_path(cwd);
  EXPECT_TRUE(rel.identity_ca.is_absolute()) << rel.identity_ca;
  EXPECT_EQ(rel.identity_ca, f.identity_ca);
}

TEST(SecurityFiles, NamesTheFirstMissingFileWithTheErrnoText) {
  for (const char* missing : kFileNames) {
    TempDir tmp;
    fake_pki(tmp.path());
    fs::remove(tmp.path() / missing);
    const std::string what = what_of([&] { (void)tt::security_files(tmp.path(), "probe"); });
    EXPECT_NE(what.find((tmp.path() / missing).string()), std::string::npos)
        << missing << ": " << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
    EXPECT_NE(what.find("security(probe)"), std::string::npos) << what;
  }
  // Everything missing: the first one of the list is named.
  TempDir empty;
  const std::string what = what_of([&] { (void)tt::security_files(empty.path(), "probe"); });
  EXPECT_NE(what.find("identity_ca.pem"), std::string::npos) << what;
}

TEST(SecurityFiles, RejectsAPrivateKeyOthersCanRead) {
  TempDir tmp;
  fake_pki(tmp.path());
  const fs::path key = tmp.path() / "identities/probe/key.pem";
  for (const unsigned mode : {0644u, 0640u, 0604u, 0660u}) {
    fs::permissions(key, fs::perms(mode));
    try {
      (void)tt::security_files(tmp.path(), "probe");
      FAIL() << "mode " << std::oct << mode << " accepted";
    } catch (const tt::TransportError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.code(), kNotAllowedBySecurity);
      EXPECT_NE(what.find(key.string()), std::string::npos) << what;
      EXPECT_NE(what.find("chmod 600"), std::string::npos) << what;
    }
  }
  fs::permissions(key, fs::perms(0400));
  EXPECT_NO_THROW((void)tt::security_files(tmp.path(), "probe"));
}

TEST(SecurityFiles, RejectsDirectoriesEmptyFilesAndBadIdentities) {
  TempDir tmp;
  fake_pki(tmp.path());
  fs::remove(tmp.path() / "governance.p7s");
  fs::create_directory(tmp.path() / "governance.p7s");
  EXPECT_NE(
      what_of([&] { (void)tt::security_files(tmp.path(), "probe"); }).find("not a regular file"),
      std::string::npos);
  fs::remove(tmp.path() / "governance.p7s");
  write_file(tmp.path() / "governance.p7s", "");
  EXPECT_NE(what_of([&] { (void)tt::security_files(tmp.path(), "probe"); }).find("empty"),
            std::string::npos);

  for (const char* bad : {"", ".", "..", "../probe", "a/b", "a b", "a$b"}) {
    EXPECT_THROW((void)tt::security_files(tmp.path(), bad), tt::TransportError)
        << "'" << bad << "'";
  }
  EXPECT_THROW((void)tt::security_files("", "probe"), tt::TransportError);
}

TEST(SecurityFiles, RejectsPathsCycloneWouldMisread) {
  // '$' is environment-variable expansion in Cyclone's configuration and ','
  // separates its list entries: refused instead of silently loading
  // something else.
  for (const char* dir : {"pki$HOME", "pki,x"}) {
    TempDir tmp;
    fake_pki(tmp.path() / dir);
    const std::string what = what_of([&] { (void)tt::security_files(tmp.path() / dir, "probe"); });
    EXPECT_NE(what.find("cannot be passed"), std::string::npos) << what;
  }
}

// --------------------------------------------------------- security_config_xml

TEST(SecurityConfig, FragmentHasEveryFileAndTheBuiltinPlugins) {
  const tt::SecurityFiles f{"/pki/identity_ca.pem",      "/pki/identities/x/cert.pem",
                            "/pki/identities/x/key.pem", "/pki/permissions_ca.pem",
                            "/pki/governance.p7s",       "/pki/identities/x/permissions.p7s"};
  const std::string xml = tt::security_config_xml(f);
  EXPECT_EQ(xml.rfind("<CycloneDDS", 0), 0u) << xml;
  EXPECT_NE(xml.find("<Domain id=\"any\"><Security>"), std::string::npos) << xml;
  EXPECT_TRUE(xml.ends_with("</Security></Domain></CycloneDDS>")) << xml;
  EXPECT_NE(xml.find("<IdentityCA>file:/pki/identity_ca.pem</IdentityCA>"), std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<IdentityCertificate>file:/pki/identities/x/cert.pem</IdentityCertificate>"),
            std::string::npos);
  EXPECT_NE(xml.find("<PrivateKey>file:/pki/identities/x/key.pem</PrivateKey>"), std::string::npos);
  EXPECT_NE(xml.find("<PermissionsCA>file:/pki/permissions_ca.pem</PermissionsCA>"),
            std::string::npos);
  EXPECT_NE(xml.find("<Governance>file:/pki/governance.p7s</Governance>"), std::string::npos);
  EXPECT_NE(xml.find("<Permissions>file:/pki/identities/x/permissions.p7s</Permissions>"),
            std::string::npos);
  for (const char* lib : {"dds_security_auth", "dds_security_ac", "dds_security_crypto"}) {
    EXPECT_NE(xml.find(std::string("path=\"") + lib + "\""), std::string::npos) << lib;
  }
  EXPECT_EQ(xml.find('\n'), std::string::npos) << "one line, so it can sit in a URI list";
}

TEST(SecurityConfig, EscapesXmlAndRejectsDollarAndComma) {
  tt::SecurityFiles f{"/a&b/<ca>.pem", "/c", "/k", "/p", "/g", "/q'\"r"};
  const std::string xml = tt::security_config_xml(f);
  EXPECT_NE(xml.find("file:/a&amp;b/&lt;ca&gt;.pem"), std::string::npos) << xml;
  EXPECT_NE(xml.find("file:/q&apos;&quot;r"), std::string::npos) << xml;
  f.governance = "/x/${HOME}/g.p7s";
  EXPECT_THROW((void)tt::security_config_xml(f), tt::TransportError);
  f.governance = "/x,y/g.p7s";
  EXPECT_THROW((void)tt::security_config_xml(f), tt::TransportError);
}

// ---------------------------------------------------------- with a real PKI

bool have_openssl() { return std::system("command -v openssl >/dev/null 2>&1") == 0; }

// Runs make-pki.sh; "" on success, else its output.
std::string make_pki(const fs::path& dir, const std::string& options,
                     const std::string& identities) {
  const fs::path log = dir.string() + ".log";
  const std::string cmd = "bash '" + std::string(TELEOP_SOURCE_DIR) + "/deploy/pki/make-pki.sh' " +
                          options + " '" + dir.string() + "' " + identities + " >'" + log.string() +
                          "' 2>&1";
  if (std::system(cmd.c_str()) == 0) return {};
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return cmd + ":\n" + ss.str();
}

// Two independent PKIs made once per test process: "ours" with the five
// process identities, an "all" probe and an expired identity, and "theirs"
// (another CA pair) with the same names.
struct Pkis {
  TempDir tmp;
  fs::path ours = tmp.path() / "ours";
  fs::path theirs = tmp.path() / "theirs";
  std::string error;
  Pkis() {
    const std::string ids =
        "plant_sim master_node slave_node function_coordinator recorder probe:all";
    error = make_pki(ours, "", ids);
    if (error.empty()) error = make_pki(ours, "--backdate-days 10 --days 1", "expired:all");
    if (error.empty()) error = make_pki(theirs, "", ids);
  }
};

// Made on first use (tests without openssl never touch it).
const Pkis& pkis() {
  static Pkis p;
  return p;
}

#define REQUIRE_PKI()                                                                             \
  do {                                                                                            \
    if (!have_openssl()) GTEST_SKIP() << "openssl not found: cannot make a PKI with make-pki.sh"; \
    ASSERT_TRUE(pkis().error.empty()) << pkis().error;                                            \
  } while (0)

// A participant of `identity` on local domain `domain` (wire domain `wire`).
std::string secure_config(const fs::path& dir, const std::string& identity, std::uint32_t domain,
                          std::uint32_t wire) {
  return tt::loopback_config_xml(domain, wire) + "," +
         tt::security_config_xml(tt::security_files(dir, identity));
}

tt::Participant secure(const fs::path& dir, const std::string& identity, std::uint32_t domain,
                       std::uint32_t wire) {
  return tt::Participant(domain, secure_config(dir, identity, domain, wire));
}

// The message of the TransportError that creating a participant with
// `config` threw, which must come from dds_create_participant; "" if the
// participant was created.
std::string participant_creation_error(std::uint32_t domain, const std::string& config) {
  try {
    const tt::Participant p(domain, config);
  } catch (const tt::TransportError& e) {
    EXPECT_EQ(e.call(), "dds_create_participant") << e.what();
    return e.what();
  }
  return {};
}

// Collects Cyclone's log lines (and keeps them off stderr) while alive.
class LogWatch {
 public:
  LogWatch() {
    tt::set_dds_log_handler([this](tt::DdsLogLevel, std::uint32_t, std::string_view msg) {
      std::lock_guard lock(mu_);
      lines_.emplace_back(msg);
      cv_.notify_all();
    });
  }
  ~LogWatch() { tt::set_dds_log_handler({}); }
  LogWatch(const LogWatch&) = delete;
  LogWatch& operator=(const LogWatch&) = delete;
  // Waits until a line containing `text` was logged.
  bool wait_for(const std::string& text, std::chrono::nanoseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [&] {
      for (const auto& l : lines_) {
        if (l.find(text) != std::string::npos) return true;
      }
      return false;
    });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::string> lines_;
};

TEST(Secure, TwoIdentitiesExchangeASampleBitExact) {
  REQUIRE_PKI();
  const fs::path& pki = pkis().ours;
  tt::Participant plant = secure(pki, "plant_sim", 170, 170);
  tt::Participant node = secure(pki, "master_node", 171, 170);
  tt::Topic<SensorSample> tp(plant, tt::qos::lockstep());
  tt::Topic<SensorSample> tn(node, tt::qos::lockstep());
  tt::Writer<SensorSample> w(tt::Publisher(plant, "sec"), tp);
  tt::Reader<SensorSample> r(tt::Subscriber(node, "sec"), tn);
  ASSERT_TRUE(w.wait_for_readers(1, 20s)) << "secure writer and reader did not match";
  ASSERT_TRUE(r.wait_for_writers(1, 20s));

  SensorSample s{};
  s.manipulator = 1;
  s.tick = 0x0123'4567'89ab'cdefULL;
  s.position_m = std::bit_cast<double>(std::uint64_t{0x3fb9'9999'9999'999aULL});  // 0.1
  s.applied_current_A = -0.0;
  s.publish_ns = -42;
  ASSERT_TRUE(w.write(s).ok());
  tt::WaitSet ws;
  ws.attach(r.read_condition());
  std::optional<SensorSample> got;
  ASSERT_TRUE(drain_until(
      ws, r, [&](const SensorSample& x, const tt::SampleInfo&) { got = x; },
      [&] { return got.has_value(); }))
      << "no sample arrived";
  EXPECT_EQ(got->manipulator, s.manipulator);
  EXPECT_EQ(got->tick, s.tick);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got->position_m),
            std::bit_cast<std::uint64_t>(s.position_m));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got->applied_current_A),
            std::bit_cast<std::uint64_t>(-0.0));
  EXPECT_EQ(got->publish_ns, -42);
}

// A reader of commands on `node` in partition "sec", and two writers of
// them, each on its own participant: `bad`, which security must shut out,
// and `good`, which matches (discovery demonstrably works meanwhile).
struct RivalWriters {
  RivalWriters(const tt::Participant& node, const tt::Participant& bad_participant,
               const tt::Participant& good_participant)
      : tn(node, tt::qos::command()),
        tb(bad_participant, tt::qos::command()),
        tg(good_participant, tt::qos::command()),
        r(tt::Subscriber(node, "sec"), tn),
        bad(tt::Publisher(bad_participant, "sec"), tb),
        good(tt::Publisher(good_participant, "sec"), tg) {}
  tt::Topic<AccelerationCommand> tn, tb, tg;  // on node, bad_participant, good_participant
  tt::Reader<AccelerationCommand> r;
  tt::Writer<AccelerationCommand> bad, good;
};

TEST(Secure, UnauthenticatedWriterNeverMatches) {
  REQUIRE_PKI();
  LogWatch quiet;
  const fs::path& pki = pkis().ours;
  tt::Participant node = secure(pki, "master_node", 172, 172);
  tt::Participant intruder = teleop::test::loopback(173, 172);  // no security at all
  tt::Participant coordinator = secure(pki, "function_coordinator", 174, 172);
  // Creating and writing succeed (nothing tells the intruder it is shut out) ...
  const RivalWriters cmd(node, intruder, coordinator);
  // ... but only the authenticated writer matches, while discovery works.
  ASSERT_TRUE(cmd.good.wait_for_readers(1, 20s));
  EXPECT_FALSE(cmd.bad.wait_for_readers(1, 2s));
  AccelerationCommand c{};
  c.tick = 7;
  c.accel_m_s2 = 1e6;
  EXPECT_TRUE(cmd.bad.write(c).ok());
  c.tick = 8;
  c.accel_m_s2 = 1.0;
  ASSERT_TRUE(cmd.good.write(c).ok());

  tt::WaitSet ws;
  ws.attach(cmd.r.read_condition());
  std::vector<std::uint64_t> ticks;
  EXPECT_TRUE(drain_until(
      ws, cmd.r,
      [&](const AccelerationCommand& x, const tt::SampleInfo&) { ticks.push_back(x.tick); },
      [&] { return std::find(ticks.begin(), ticks.end(), 8u) != ticks.end(); }))
      << "the authenticated command did not arrive";
  EXPECT_EQ(ticks, std::vector<std::uint64_t>{8}) << "only the authenticated command arrives";
  EXPECT_EQ(cmd.r.matched().current_count, 1u);
  EXPECT_EQ(cmd.bad.matched().total_count, 0u);
}

TEST(Secure, IdentityOfAnotherCaIsRejected) {
  REQUIRE_PKI();
  LogWatch log;
  tt::Participant node = secure(pkis().ours, "master_node", 175, 175);
  // A complete, self-consistent PKI of its own, just not ours.
  tt::Participant foreign = secure(pkis().theirs, "function_coordinator", 176, 175);
  tt::Participant coordinator = secure(pkis().ours, "function_coordinator", 177, 175);
  const RivalWriters cmd(node, foreign, coordinator);
  ASSERT_TRUE(cmd.good.wait_for_readers(1, 20s));
  // The handshake fails on the certificate chain, and nothing matches.
  EXPECT_TRUE(log.wait_for("Certificate not valid", 10s)) << "no failed handshake logged";
  EXPECT_FALSE(cmd.bad.wait_for_readers(1, 2s));
  EXPECT_EQ(cmd.r.matched().current_count, 1u);
}

TEST(Secure, UngrantedTopicEntityCreationRefused) {
  REQUIRE_PKI();
  LogWatch quiet;
  // The recorder may only read plant_truth/function_status and use heartbeats.
  tt::Participant rec = secure(pkis().ours, "recorder", 178, 178);
  const tt::Publisher pub(rec, "sec");
  const tt::Subscriber sub(rec, "sec");
  tt::Topic<Heartbeat> hb(rec, tt::qos::heartbeat());
  EXPECT_NO_THROW(tt::Writer<Heartbeat>(pub, hb));
  // It may create the command topic (every process creates all topics) ...
  tt::Topic<AccelerationCommand> cmd(rec, tt::qos::command());
  // ... but neither write nor read it.
  try {
    tt::Writer<AccelerationCommand> w(pub, cmd);
    FAIL() << "writer on teleop/accel_cmd created without a grant";
  } catch (const tt::TransportError& e) {
    EXPECT_EQ(e.code(), kNotAllowedBySecurity) << e.what();
    EXPECT_NE(std::string(e.what()).find("teleop/accel_cmd"), std::string::npos) << e.what();
  }
  try {
    tt::Reader<AccelerationCommand> r(sub, cmd);
    FAIL() << "reader on teleop/accel_cmd created without a grant";
  } catch (const tt::TransportError& e) {
    EXPECT_EQ(e.code(), kNotAllowedBySecurity) << e.what();
  }
  // The topic-creation grant is for a partition no system uses.
  try {
    tt::Subscriber other(rec, "no-access");
    tt::Reader<AccelerationCommand> r(other, cmd);
    FAIL() << "the topic-creation grant let a reader be created in partition teleop.no-access";
  } catch (const tt::TransportError& e) {
    EXPECT_EQ(e.code(), kNotAllowedBySecurity) << e.what();
  }
}

TEST(Secure, ExpiredCertificateFailsParticipantCreation) {
  REQUIRE_PKI();
  LogWatch quiet;
  const std::string what =
      participant_creation_error(179, secure_config(pkis().ours, "expired", 179, 179));
  ASSERT_FALSE(what.empty()) << "participant created with an expired certificate";
  EXPECT_NE(what.find("certificate has expired"), std::string::npos) << what;
  EXPECT_NE(what.find("CN=expired"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

TEST(Secure, PermissionsSignedByAnotherCaFailParticipantCreation) {
  REQUIRE_PKI();
  LogWatch quiet;
  TempDir tmp;
  const fs::path wrong = tmp.path() / "permissions.p7s";
  const fs::path& theirs = pkis().theirs;
  const std::string cmd = "openssl smime -sign -text -in '" +
                          (pkis().ours / "identities/plant_sim/permissions.xml").string() +
                          "' -out '" + wrong.string() + "' -signer '" +
                          (theirs / "permissions_ca.pem").string() + "' -inkey '" +
                          (theirs / "ca/permissions_ca.key").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  tt::SecurityFiles f = tt::security_files(pkis().ours, "plant_sim");
  f.permissions = wrong;
  const std::string what = participant_creation_error(180, tt::loopback_config_xml(180) + "," +
                                                               tt::security_config_xml(f));
  ASSERT_FALSE(what.empty()) << "participant created with permissions signed by another CA";
  EXPECT_NE(what.find("validating local permissions"), std::string::npos) << what;
  EXPECT_NE(what.find("PKCS7"), std::string::npos) << what;
  EXPECT_NE(what.find("Verify error"), std::string::npos) << what;
}

TEST(Secure, FragmentFirstInAUriListWinsOverTheFilesSecurity) {
  // The processes' form: "<fragment>,file://<--dds-config>". Cyclone uses
  // the first Security element of the list: the fragment's, not the file's
  // (whose files do not exist here, so using it would fail).
  REQUIRE_PKI();
  TempDir tmp;
  std::string file = tt::loopback_config_xml();
  const std::string missing = (tmp.path() / "missing").string();
  tt::SecurityFiles nowhere{missing, missing, missing, missing, missing, missing};
  const std::string inner = tt::security_config_xml(nowhere);
  const std::string sec =
      inner.substr(inner.find("<Security>"), inner.find("</Domain>") - inner.find("<Security>"));
  file.insert(file.find("  </Domain>"), sec + "\n");
  write_file(tmp.path() / "cyclonedds.xml", file);
  const std::string uri = "file://" + (tmp.path() / "cyclonedds.xml").string();
  LogWatch quiet;
  EXPECT_THROW(tt::Participant(181, uri), tt::TransportError)
      << "the file's own Security is broken";
  EXPECT_NO_THROW(tt::Participant(
      181, tt::security_config_xml(tt::security_files(pkis().ours, "plant_sim")) + "," + uri));
}

}  // namespace
