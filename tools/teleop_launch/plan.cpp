#include "plan.hpp"

#include <unistd.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "teleop/launch/cli.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/transport/config.hpp"

namespace fs = std::filesystem;

namespace teleop_launch {

using teleop::process::CommonOptions;
using teleop::scenario::Role;
using teleop::scenario::Scenario;

namespace {

// Manipulator i's site: 1 when a link puts its node away from the coordinator.
int site_of(const Scenario& s, std::size_t i) {
  return s.link && s.link->remote.size() > i && s.link->remote[i] ? 1 : 0;
}

// One plant_sim per site for the manipulators with a `dds` drive there (all
// of them, on one site: no --manipulators).
void plan_plants(const Scenario& s, std::vector<Planned>& plan) {
  for (int site = 0; site < (s.link ? 2 : 1); ++site) {
    std::string over_dds;
    std::vector<std::size_t> subset;
    for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
      if (s.manipulators[i].drive != "dds" || site_of(s, i) != site) continue;
      over_dds += (over_dds.empty() ? "" : ",") + s.manipulators[i].id;
      subset.push_back(i);
    }
    if (subset.empty()) continue;
    if (s.link) {
      try {
        (void)teleop::scenario::make_plant(s, subset);
      } catch (const std::exception& e) {
        throw UsageError("link: the manipulators on " +
                         std::string(site == 0 ? "the coordinator's site" : "the other site") +
                         " (" + over_dds + ") cannot have a plant of their own: " + e.what());
      }
    }
    Planned plant{site == 0 ? "plant_sim" : "plant_sim.remote", "plant_sim", {}, {}, true, site};
    if (subset.size() != s.manipulators.size()) plant.args = {"--manipulators", over_dds};
    plan.push_back(std::move(plant));
  }
}

}  // namespace

std::vector<Planned> plan_processes(const Scenario& s, bool standby, const std::string& drive) {
  std::vector<Planned> plan;
  const bool across = s.link && std::find(s.link->remote.begin(), s.link->remote.end(), true) !=
                                    s.link->remote.end();
  if (across) plan.push_back({"teleop_link", "teleop_link", {}, {}, false, 0});
  plan_plants(s, plan);
  std::size_t masters = 0;
  for (const auto& m : s.manipulators) masters += m.role == Role::master ? 1 : 0;
  const std::size_t slaves = s.manipulators.size() - masters;
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    const auto& m = s.manipulators[i];
    const bool master = m.role == Role::master;
    const std::string program = master ? "master_node" : "slave_node";
    const bool unique = (master ? masters : slaves) == 1;
    Planned node{unique ? program : program + "." + m.id, program, {"--manipulator", m.id}, {}};
    if (!drive.empty()) node.args.insert(node.args.end(), {"--drive", drive});
    node.clock = m.drive != "dds";
    node.site = site_of(s, i);
    if (node.clock) node.args.push_back("--expect-recorder");
    plan.push_back(std::move(node));
  }
  plan.push_back({"function_coordinator", "function_coordinator", {}, {}});
  if (standby) {
    plan.push_back({"function_coordinator.standby", "function_coordinator", {"--standby"}, {}});
  }
  return plan;
}

std::vector<Planned> order_processes(std::vector<Planned> plan, const std::string& order) {
  if (order.empty()) return plan;
  if (order == "shuffle") {
    std::mt19937 rng(static_cast<unsigned>(std::random_device{}()));
    std::shuffle(plan.begin(), plan.end(), rng);
    return plan;
  }
  std::vector<Planned> ordered;
  std::stringstream ss(order);
  for (std::string item; std::getline(ss, item, ',');) {
    auto it =
        std::find_if(plan.begin(), plan.end(), [&](const Planned& p) { return p.name == item; });
    if (it == plan.end()) {
      std::string names;
      for (const auto& p : plan) names += (names.empty() ? "" : ",") + p.name;
      throw UsageError("--start-order: no process '" + item + "' in this run (have " + names + ")");
    }
    ordered.push_back(*it);
    plan.erase(it);
  }
  if (!plan.empty()) {
    throw UsageError("--start-order must name every process once (missing " + plan.front().name +
                     ")");
  }
  return ordered;
}

namespace {

// The processes' executables: next to this one when installed, or in the
// build tree's sibling directories.
fs::path find_executable(const fs::path& bin_dir, const std::string& name) {
  std::vector<fs::path> candidates;
  if (!bin_dir.empty()) {
    candidates = {bin_dir / name, bin_dir / name / name};
  } else {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec).parent_path();
    // Installed side by side; in the build tree build/<name>/<name> or,
    // for the tools (teleop_link), build/tools/<name>/<name>.
    candidates = {self / name, self.parent_path().parent_path() / name / name,
                  self.parent_path() / name / name};
  }
  for (const auto& c : candidates) {
    if (::access(c.c_str(), X_OK) == 0) return c;
  }
  throw std::runtime_error("cannot find the " + name + " executable (looked at " +
                           candidates.front().string() + "); use --bin-dir");
}

Scenario load_checked(const CommonOptions& options) {
  try {
    Scenario s = teleop::scenario::load_scenario(options.scenario_path);
    teleop::scenario::apply_link_options(s, options.link_spec, options.delay_compensation);
    (void)teleop::scenario::make_coordinator(s);
    teleop::process::validate_common_options(options, s);
    return s;
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
}

}  // namespace

Plan make_plan(const LaunchOptions& o) {
  Plan plan{load_checked(o.common), {}};
  if (o.standby && o.common.mode != teleop::process::Mode::realtime) {
    throw UsageError("--standby-coordinator needs --mode realtime");
  }
  if (o.standby && plan.scenario.link) {
    throw UsageError(
        "--standby-coordinator with a link: teleop_link forwards one coordinator's commands");
  }
  if (plan.scenario.link && o.remote_domain == o.common.domain) {
    throw UsageError("--remote-domain: the link's two sites need two DDS domains (both are " +
                     std::to_string(o.common.domain) + ")");
  }
  if (!o.cpus.empty()) {
    try {
      teleop::launch::pin_to_cpus(teleop::launch::parse_cpu_list(o.cpus));
    } catch (const std::exception& e) {
      throw UsageError(std::string("--cpus: ") + e.what());
    }
  }
  if (!o.drive.empty()) {
    for (std::size_t i = 0; i < plan.scenario.manipulators.size(); ++i) {
      try {
        teleop::scenario::set_drive(plan.scenario, i, o.drive);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--drive: ") + e.what());
      }
    }
    try {
      teleop::scenario::check_distributed(plan.scenario);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--drive ") + o.drive + ": " + e.what());
    }
  }
  for (const auto& m : plan.scenario.manipulators) {
    if (m.drive != "dds" && m.drive != "local") {
      throw UsageError("manipulator '" + m.id + "' has drive '" + m.drive +
                       "': teleop_launch runs the stock nodes (drives dds and local); start a "
                       "node with its own drive from its own executable");
    }
  }
  plan.children = order_processes(plan_processes(plan.scenario, o.standby, o.drive), o.start_order);
  for (auto& child : plan.children) child.executable = find_executable(o.bin_dir, child.program);
  return plan;
}

teleop::launch::ChildSpec child_spec(const Planned& child, const CommonOptions& o,
                                     const fs::path& dir, std::chrono::milliseconds start_delay) {
  teleop::launch::ChildSpec spec;
  spec.name = child.name;
  spec.executable = child.executable;
  spec.args = {fs::absolute(o.scenario_path).string(),
               "--mode",
               teleop::process::to_string(o.mode),
               "--domain",
               std::to_string(o.domain),
               "--system-id",
               o.system_id,
               "--dds-config",
               fs::absolute(o.dds_config).string(),
               "--log-level",
               o.log_level,
               "--startup-timeout",
               fmt::format("{}", o.startup_timeout_s),
               "--rt-priority",
               std::to_string(o.rt_priority),
               "--idle-latency-us",
               std::to_string(o.idle_latency_us),
               "--report",
               fs::absolute(dir / "logs" / (child.name + ".json")).string()};
  spec.args.insert(spec.args.end(), child.args.begin(), child.args.end());
  if (o.duration_s > 0.0) {
    spec.args.push_back("--duration");
    spec.args.push_back(fmt::format("{}", o.duration_s));
  }
  for (const auto& [option, value] : {std::pair{"--link", &o.link_spec},
                                      std::pair{"--delay-compensation", &o.delay_compensation}}) {
    if (value->empty()) continue;
    spec.args.push_back(option);
    spec.args.push_back(*value);
  }
  if (child.program == "plant_sim" || child.name == "function_coordinator") {
    spec.args.push_back("--expect-recorder");
  }
  if (!o.security_dir.empty()) {
    spec.args.push_back("--security");
    spec.args.push_back(fs::absolute(o.security_dir).string());
  }
  spec.log_file = dir / "logs" / (child.name + ".log");
  spec.start_delay = start_delay;
  return spec;
}

std::string dds_config_xml(std::uint32_t domain, int xmit_lossiness) {
  std::string xml = teleop::transport::loopback_config_xml(domain);
  if (xmit_lossiness > 0) {
    const std::string tag = "  </Domain>";
    xml.insert(
        xml.rfind(tag),
        fmt::format("    <Internal><Test><XmitLossiness>{}</XmitLossiness></Test></Internal>\n",
                    xmit_lossiness));
  }
  return xml;
}

}  // namespace teleop_launch
