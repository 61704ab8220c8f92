#include "register_example_drive.hpp"

#include <sys/socket.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace teleop::drive::example {

namespace {

bool parse_number(std::string_view text, double& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

bool parse_positive(std::string_view text, double& out) {
  return parse_number(text, out) && out > 0.0;
}

bool parse_non_negative(std::string_view text, double& out) {
  return parse_number(text, out) && out >= 0.0;
}

// One --drive-arg key: what it expects, whether it is the simulated
// device's, and how its value is stored (false: the value does not parse).
struct ArgKey {
  const char* name;
  const char* expected;
  bool device_only;  // applies to device=sim only
  bool tty_only;     // applies to a tty only
  bool (*set)(ExampleDriveArgs& args, std::string_view value);
};

const ArgKey arg_keys[] = {
    {"device", "sim or a tty path", false, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       a.simulated = v == "sim";
       a.serial.device = a.simulated ? "" : std::string(v);
       return !v.empty();
     }},
    {"baud", "a termios rate (9600 … 4000000)", false, true,
     [](ExampleDriveArgs& a, std::string_view v) {
       const char* end = v.data() + v.size();
       const auto [ptr, ec] = std::from_chars(v.data(), end, a.serial.baud);
       return ec == std::errc() && ptr == end && baud_constant(a.serial.baud) != 0;
     }},
    {"counts_per_m", "a positive number", false, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_positive(v, a.serial.counts_per_m);
     }},
    {"timeout_s", "a positive number of seconds", false, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_positive(v, a.serial.reply_timeout_s);
     }},
    {"start_timeout_s", "a positive number of seconds", false, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_positive(v, a.serial.start_timeout_s);
     }},
    {"mass_kg", "a positive number", true, false,
     [](ExampleDriveArgs& a, std::string_view v) { return parse_positive(v, a.device.mass_kg); }},
    {"viscous_Ns_per_m", "a non-negative number", true, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_non_negative(v, a.device.viscous_Ns_per_m);
     }},
    {"brake_damping_Ns_per_m", "a non-negative number", true, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_non_negative(v, a.device.brake_damping_Ns_per_m);
     }},
    {"watchdog_s", "a positive number of seconds", true, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_positive(v, a.device.watchdog_s);
     }},
    {"position_m", "a number", true, false,
     [](ExampleDriveArgs& a, std::string_view v) {
       return parse_number(v, a.device.initial_position_m);
     }},
};
constexpr std::size_t key_count = sizeof arg_keys / sizeof arg_keys[0];

std::string known_keys() {
  std::string text;
  for (const ArgKey& k : arg_keys) text += (text.empty() ? "" : ", ") + std::string(k.name);
  return text;
}

[[noreturn]] void refuse(const std::string& arg, const std::string& why) {
  throw std::invalid_argument("example drive: --drive-arg '" + arg + "': " + why);
}

std::size_t find_key(const std::string& arg, std::string_view key) {
  for (std::size_t i = 0; i < key_count; ++i) {
    if (key == arg_keys[i].name) return i;
  }
  refuse(arg, "unknown key '" + std::string(key) + "' (known: " + known_keys() + ")");
}

// Sets a device=sim-only key on a tty, or a tty-only key on the simulation, refused.
void check_applies(const ExampleDriveArgs& args, const std::string (&given)[key_count]) {
  for (std::size_t i = 0; i < key_count; ++i) {
    if (given[i].empty()) continue;
    if (arg_keys[i].device_only && !args.simulated) refuse(given[i], "applies to device=sim only");
    if (arg_keys[i].tty_only && args.simulated) refuse(given[i], "applies to a tty device only");
  }
}

// The simulated drive: the example drive on one end of a socketpair, a
// SimulatedDevice on the other, each owning its end.
class SimulatedExampleDrive final : public Drive {
 public:
  SimulatedExampleDrive(ExampleSerialConfig serial, UniqueFd device_end,
                        const SimulatedDeviceParams& device)
      : drive_(std::move(serial)), device_(device_end.release(), device) {}

  void start() override { drive_.start(); }
  Reading read() noexcept override { return drive_.read(); }
  void write(const Command& command) noexcept override { drive_.write(command); }
  void stop() noexcept override { drive_.stop(); }

 private:
  ExampleSerialDrive drive_;
  SimulatedDevice device_;
};

}  // namespace

ExampleDriveArgs parse_example_drive_args(const DriveSpec& spec) {
  ExampleDriveArgs args;
  std::string given[key_count];
  for (const std::string& arg : spec.args) {
    const auto eq = arg.find('=');
    if (eq == std::string::npos || eq == 0)
      refuse(arg, "expected key=value (keys: " + known_keys() + ")");
    const std::string_view key(arg.data(), eq), value(arg.data() + eq + 1, arg.size() - eq - 1);
    const std::size_t i = find_key(arg, key);
    if (!given[i].empty())
      refuse(arg, "'" + std::string(key) + "' given twice (first '" + given[i] + "')");
    given[i] = arg;
    if (!arg_keys[i].set(args, value)) refuse(arg, std::string("expected ") + arg_keys[i].expected);
  }
  check_applies(args, given);
  args.serial.period_s = spec.period_s;
  args.serial.current_limit_A = spec.current_limit_A;
  args.device.kt_N_per_A = spec.kt_N_per_A;
  args.device.current_limit_A = spec.current_limit_A;
  args.device.counts_per_m = args.serial.counts_per_m;
  return args;
}

std::unique_ptr<Drive> make_example_drive(const DriveSpec& spec) {
  ExampleDriveArgs args = parse_example_drive_args(spec);
  if (!args.simulated) return std::make_unique<ExampleSerialDrive>(std::move(args.serial));
  int ends[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, ends) != 0) {
    throw std::runtime_error(std::string("example drive: socketpair: ") + std::strerror(errno));
  }
  UniqueFd device_end(ends[1]);
  args.serial.fd = ends[0];
  return std::make_unique<SimulatedExampleDrive>(std::move(args.serial), std::move(device_end),
                                                 args.device);
}

void register_example_drive() { register_drive("example", make_example_drive); }

}  // namespace teleop::drive::example
