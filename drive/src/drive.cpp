#include "teleop/drive/drive.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

namespace teleop::drive {

const char* to_string(Mode mode) noexcept {
  switch (mode) {
    case Mode::active: return "active";
    case Mode::brake: return "brake";
    case Mode::off: return "off";
  }
  return "?";
}

std::string describe_faults(std::uint32_t faults) {
  if (faults == 0) return "none";
  const std::pair<std::uint32_t, const char*> names[] = {
      {fault_communication, "communication"}, {fault_encoder, "encoder"},
      {fault_overcurrent, "overcurrent"},     {fault_overtemperature, "overtemperature"},
      {fault_undervoltage, "undervoltage"},   {fault_device, "device"}};
  std::string out;
  for (const auto& [bit, name] : names) {
    if (faults & bit) out += (out.empty() ? "" : ", ") + std::string(name);
  }
  return out.empty() ? "unknown" : out;
}

namespace {
struct Registry {
  std::mutex mutex;
  std::map<std::string, Factory> factories;
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

void register_drive(const std::string& name, Factory factory) {
  if (name == "dds" || name == "local") {
    throw std::invalid_argument("drive '" + name + "' is a stock drive: choose another name");
  }
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  if (!r.factories.emplace(name, std::move(factory)).second) {
    throw std::invalid_argument("drive '" + name + "' is registered already");
  }
}

bool has_drive(const std::string& name) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  return r.factories.count(name) != 0;
}

std::vector<std::string> registered_drives() {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  std::vector<std::string> out;
  for (const auto& [name, f] : r.factories) out.push_back(name);
  return out;
}

std::unique_ptr<Drive> make_drive(const std::string& name, const DriveSpec& spec) {
  Factory f;
  {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    const auto it = r.factories.find(name);
    if (it != r.factories.end()) f = it->second;
  }
  if (!f) throw std::invalid_argument("unknown drive '" + name + "'");
  return f(spec);
}

}  // namespace teleop::drive
