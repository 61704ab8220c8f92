#include "teleop/drive/drive.hpp"

#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace teleop::drive {

const char* to_string(Mode mode) noexcept {
  switch (mode) {
    case Mode::active: return "active";
    case Mode::brake: return "brake";
    case Mode::off: return "off";
  }
  return "unknown";
}

std::string describe_faults(std::uint32_t faults) {
  if (faults == 0) return "none";
  static constexpr std::pair<std::uint32_t, const char*> names[] = {
      {fault_communication, "communication"}, {fault_encoder, "encoder"},
      {fault_overcurrent, "overcurrent"},     {fault_overtemperature, "overtemperature"},
      {fault_undervoltage, "undervoltage"},   {fault_device, "device"},
  };
  std::string text;
  std::uint32_t named = 0;
  for (const auto& [bit, name] : names) {
    if ((faults & bit) == 0) continue;
    text += (text.empty() ? "" : ", ") + std::string(name);
    named |= bit;
  }
  // Bits the interface does not name are shown by number, not dropped.
  for (std::uint32_t bit = 0; bit < 32; ++bit) {
    const std::uint32_t mask = 1u << bit;
    if ((faults & mask) == 0 || (named & mask) != 0) continue;
    text += (text.empty() ? "bit " : ", bit ") + std::to_string(bit);
  }
  return text;
}

namespace {

// The drives a node knows besides the stock ones. Written at start-up
// (register_drive before node_main), read when a node makes its drive.
struct Registry {
  std::mutex mutex;
  std::map<std::string, Factory> factories;  // sorted by name
};

Registry& registry() {
  static Registry r;
  return r;
}

constexpr const char* stock_drives[] = {"dds", "local"};

std::string joined(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

}  // namespace

void register_drive(const std::string& name, Factory factory) {
  if (name.empty()) throw std::invalid_argument("register_drive: the drive name is empty");
  for (const char* stock : stock_drives) {
    if (name == stock) {
      throw std::invalid_argument("register_drive: '" + name +
                                  "' is a stock drive name (reserved: dds, local)");
    }
  }
  if (!factory) throw std::invalid_argument("register_drive: '" + name + "' has no factory");
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  if (!r.factories.emplace(name, std::move(factory)).second) {
    throw std::invalid_argument("register_drive: a drive named '" + name +
                                "' is already registered");
  }
}

bool has_drive(const std::string& name) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  return r.factories.count(name) != 0;
}

std::unique_ptr<Drive> make_drive(const std::string& name, const DriveSpec& spec) {
  Factory factory;
  {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    const auto it = r.factories.find(name);
    if (it != r.factories.end()) factory = it->second;
  }
  // The factory runs outside the lock: it may open a bus or start a thread.
  if (!factory) {
    throw std::invalid_argument("unknown drive '" + name + "' (registered: " +
                                joined(registered_drives()) + "; stock: dds, local)");
  }
  std::unique_ptr<Drive> drive = factory(spec);
  if (!drive) throw std::runtime_error("drive '" + name + "': its factory returned no drive");
  return drive;
}

std::vector<std::string> registered_drives() {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  names.reserve(r.factories.size());
  for (const auto& entry : r.factories) names.push_back(entry.first);
  return names;
}

}  // namespace teleop::drive
