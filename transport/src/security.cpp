#include "teleop/transport/security.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>

#include "dds_util.hpp"

namespace teleop::transport {
namespace {

namespace fs = std::filesystem;

std::string who_for(const std::string& identity) { return "security(" + identity + ")"; }

// '$' would be expanded by Cyclone as an environment variable reference in
// any configuration value; ',' separates the entries of a configuration
// list. Refuse both rather than let Cyclone load some other file.
void check_path_chars(const std::string& who, const char* what, const fs::path& p) {
  const std::string s = p.string();
  if (s.find_first_of("$,") != std::string::npos) {
    detail::fail(who, std::string("use ") + what, DDS_RETCODE_BAD_PARAMETER,
                 s + ": a path with '$' or ',' cannot be passed to Cyclone's configuration");
  }
}

// Opens `p` for reading as the calling user: the real test of what Cyclone
// will be able to load. `is_key` also demands that group and others have no
// access, like ssh does for its keys.
void check_file(const std::string& who, const char* what, const fs::path& p, bool is_key) {
  check_path_chars(who, what, p);
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    detail::fail(who, std::string("open ") + what, DDS_RETCODE_ERROR,
                 p.string() + ": " + std::strerror(err) +
                     (err == ENOENT ? " (make-pki.sh writes it; see docs/deploy.md)" : ""));
  }
  struct stat st {};
  const int rc = ::fstat(fd, &st);
  const int err = errno;
  char byte = 0;
  const ssize_t n = rc == 0 && S_ISREG(st.st_mode) ? ::read(fd, &byte, 1) : 0;
  const int read_err = errno;
  ::close(fd);
  if (rc != 0) {
    detail::fail(who, std::string("stat ") + what, DDS_RETCODE_ERROR,
                 p.string() + ": " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    detail::fail(who, std::string("open ") + what, DDS_RETCODE_ERROR,
                 p.string() + ": not a regular file");
  }
  if (n < 0) {
    detail::fail(who, std::string("read ") + what, DDS_RETCODE_ERROR,
                 p.string() + ": " + std::strerror(read_err));
  }
  if (n == 0) {
    detail::fail(who, std::string("read ") + what, DDS_RETCODE_ERROR,
                 p.string() + ": file is empty");
  }
  if (is_key && (st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    detail::fail(who, std::string("use ") + what, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY,
                 p.string() + ": private key is accessible by group or others (mode " + mode +
                     "): chmod 600 " + p.string());
  }
}

void append_escaped(std::string& out, std::string_view s) {
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c; break;
    }
  }
}

void append_uri_element(std::string& out, const char* element, const fs::path& p) {
  check_path_chars("security_config_xml", element, p);
  out += "<";
  out += element;
  out += ">file:";
  append_escaped(out, p.string());
  out += "</";
  out += element;
  out += ">";
}

// <element><Library path="library" initFunction="init_<function>"
// finalizeFunction="finalize_<function>"/> and a URI element per file.
void append_plugin(std::string& out, const char* element, const char* library, const char* function,
                   std::initializer_list<std::pair<const char*, const fs::path*>> files) {
  out += std::string("<") + element + R"(><Library path=")" + library + R"(" initFunction="init_)" +
         function + R"(" finalizeFunction="finalize_)" + function + R"("/>)";
  for (const auto& [file_element, path] : files) append_uri_element(out, file_element, *path);
  out += std::string("</") + element + ">";
}

}  // namespace

SecurityFiles security_files(const fs::path& dir, const std::string& identity) {
  const std::string who = who_for(identity);
  bool ok = !identity.empty() && identity != "." && identity != "..";
  for (const char c : identity) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    ok = ok && (alnum || c == '_' || c == '-' || c == '.');
  }
  if (!ok) {
    detail::fail(who, "security_files", DDS_RETCODE_BAD_PARAMETER,
                 "an identity must be a non-empty name of [A-Za-z0-9_.-] (a process name)");
  }
  if (dir.empty())
    detail::fail(who, "security_files", DDS_RETCODE_BAD_PARAMETER, "no security directory given");
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec).lexically_normal();
  if (ec)
    detail::fail(who, "security_files", DDS_RETCODE_ERROR, dir.string() + ": " + ec.message());
  const fs::path id = root / "identities" / identity;

  SecurityFiles f{root / "identity_ca.pem",    id / "cert.pem",         id / "key.pem",
                  root / "permissions_ca.pem", root / "governance.p7s", id / "permissions.p7s"};
  check_file(who, "identity CA", f.identity_ca, false);
  check_file(who, "identity certificate", f.identity_certificate, false);
  check_file(who, "private key", f.private_key, true);
  check_file(who, "permissions CA", f.permissions_ca, false);
  check_file(who, "governance", f.governance, false);
  check_file(who, "permissions", f.permissions, false);
  return f;
}

std::string security_config_xml(const SecurityFiles& f) {
  // Library paths are the plugins' short names: Cyclone resolves them next
  // to libddsc (on Debian its private lib dir).
  std::string x = R"(<CycloneDDS xmlns="https://cdds.io/config"><Domain id="any"><Security>)";
  append_plugin(x, "Authentication", "dds_security_auth", "authentication",
                {{"IdentityCA", &f.identity_ca},
                 {"IdentityCertificate", &f.identity_certificate},
                 {"PrivateKey", &f.private_key}});
  append_plugin(x, "AccessControl", "dds_security_ac", "access_control",
                {{"PermissionsCA", &f.permissions_ca},
                 {"Governance", &f.governance},
                 {"Permissions", &f.permissions}});
  append_plugin(x, "Cryptographic", "dds_security_crypto", "crypto", {});
  x += "</Security></Domain></CycloneDDS>";
  return x;
}

}  // namespace teleop::transport
