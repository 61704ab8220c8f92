// teleop_ctl: an operator's request to a running system (switch a phase,
// clutch, retune a gain), answered by the function coordinator.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "teleop/launch/cli.hpp"
#include "teleop/process/common.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/transport/transport.hpp"

namespace {

using teleop::process::CommonOptions;
namespace msg = teleop::msg;
namespace transport = teleop::transport;

// Exit codes: 0 accepted, 1 rejected, 2 bad arguments, 3 no coordinator
// answered in time, 4 a DDS or security error.
constexpr int kRejected = 1;
constexpr int kNoAnswer = 3;
constexpr int kSetupError = 4;

struct Args {
  CommonOptions common;
  std::optional<std::uint64_t> at_tick;
  double timeout_s = 10.0;
  std::string phase, clutch, target, value;  // the subcommands' arguments
  std::string text;                          // the request they make
};

void add_requests(CLI::App& app, Args& a) {
  auto* p = app.add_subcommand("phase", "switch to the named phase (scheduled phases stop firing)");
  p->add_option("name", a.phase, "the phase")->required();
  p->callback([&a] { a.text = "phase " + a.phase; });
  auto* c =
      app.add_subcommand("clutch", "clutch on: to the phase named clutch; off: back, indexed");
  c->add_option("state", a.clutch, "on or off")->required()->check(CLI::IsMember({"on", "off"}));
  c->callback([&a] { a.text = "clutch " + a.clutch; });
  auto* s = app.add_subcommand("set",
                               "retune FUNCTION.KEY to VALUE: a controller gain or the "
                               "reference, ramped over the phase's ramp_s, or coefficients[I] "
                               "(a scale), at once");
  s->add_option("target", a.target, "FUNCTION.KEY, e.g. position_difference.C")->required();
  s->add_option("value", a.value, "the new value")->required();
  s->callback([&a] { a.text = "set " + a.target + " " + a.value; });
  app.require_subcommand(1);
}

std::uint64_t new_request_id() {
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return (static_cast<std::uint64_t>(now) << 16) ^ static_cast<std::uint64_t>(::getpid());
}

bool wait_until(double timeout_s, const std::function<bool()>& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

int send(const Args& a) {
  CommonOptions o = a.common;
  if (o.identity.empty()) o.identity = "operator";
  std::optional<std::string> config = teleop::process::participant_config(o);
  if (o.dds_config.empty() && std::getenv("CYCLONEDDS_URI") == nullptr) {
    // As teleop_launch runs: pinned to loopback.
    const std::string loopback = transport::loopback_config_xml(o.domain);
    config = config ? *config + "," + loopback : loopback;
  }
  transport::Participant participant(o.domain, config);
  transport::Publisher publisher(participant, o.system_id);
  transport::Subscriber subscriber(participant, o.system_id);
  transport::Topic<msg::ControlRequest> request_topic(participant,
                                                      teleop::process::recording_qos());
  transport::Topic<msg::ControlReply> reply_topic(participant, teleop::process::recording_qos());
  transport::Writer<msg::ControlRequest> out(publisher, request_topic);
  transport::Reader<msg::ControlReply> in(subscriber, reply_topic);
  const bool matched = wait_until(a.timeout_s, [&] {
    return out.matched().current_count >= 1 && in.matched().current_count >= 1;
  });
  if (!matched) {
    std::cerr << "teleop_ctl: no function coordinator of system '" << o.system_id << "' on domain "
              << o.domain << " within " << a.timeout_s << " s\n";
    return kNoAnswer;
  }
  msg::ControlRequest request{};
  request.request_id = new_request_id();
  request.has_at_tick = a.at_tick.has_value();
  request.at_tick = a.at_tick.value_or(0);
  std::snprintf(request.text, sizeof request.text, "%s", a.text.c_str());
  if (const transport::Status rc = out.write(request); !rc) {
    std::cerr << "teleop_ctl: the request could not be sent: " << transport::retcode_text(rc.code())
              << "\n";
    return kSetupError;
  }
  msg::ControlReply reply{};
  transport::SampleInfo info;
  const bool answered = wait_until(a.timeout_s, [&] {
    while (in.take(reply, info) > 0) {
      if (info.valid_data && reply.request_id == request.request_id) return true;
    }
    return false;
  });
  if (!answered) {
    std::cerr << "teleop_ctl: no answer within " << a.timeout_s << " s\n";
    return kNoAnswer;
  }
  const std::string text(reply.text, strnlen(reply.text, sizeof reply.text));
  if (reply.accepted) {
    std::cout << "'" << text << "' accepted at tick " << reply.tick << "\n";
    return 0;
  }
  std::cout << "'" << text << "' rejected: "
            << std::string(reply.reason, strnlen(reply.reason, sizeof reply.reason)) << "\n";
  return kRejected;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{
      "Sends an operator's request to a running teleop system and prints the function "
      "coordinator's answer ('accepted at tick K' or 'rejected: <reason>').\n"
      "Exit status: 0 accepted, 1 rejected, 2 bad arguments, 3 no answer, 4 DDS error.",
      "teleop_ctl"};
  app.add_option("--domain", a.common.domain, "DDS domain id")
      ->check(CLI::Range(std::uint32_t{0}, teleop::process::kMaxDomain))
      ->default_val(0);
  app.add_option("--system-id", a.common.system_id, "system id (DDS partition teleop.<id>)")
      ->check(teleop::process::system_id_error)
      ->default_val("default");
  app.add_option("--dds-config", a.common.dds_config,
                 "Cyclone DDS configuration file (default: CYCLONEDDS_URI, or else pinned to "
                 "loopback as teleop_launch runs are; a deployment gives its own, e.g. "
                 "deploy/cyclonedds/two-host.xml)")
      ->check(CLI::ExistingFile);
  app.add_option("--security", a.common.security_dir,
                 "DDS Security on: the directory make-pki.sh wrote; uses the identity's files")
      ->check(CLI::ExistingDirectory);
  app.add_option("--identity", a.common.identity,
                 "the identity under --security (default operator: the role allowed to send "
                 "requests)");
  app.add_option("--at-tick", a.at_tick,
                 "apply at this tick (the request is rejected if the tick is already computed)");
  app.add_option("--timeout", a.timeout_s, "seconds to wait for the coordinator and its answer")
      ->check(CLI::Range(0.1, 3600.0))
      ->default_val(10.0);
  add_requests(app, a);
  teleop::process::one_line_parse_errors(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : teleop::launch::kExitUsage;
  }
  try {
    return send(a);
  } catch (const std::exception& e) {
    std::cerr << "teleop_ctl: " << e.what() << "\n";
    return kSetupError;
  }
}
