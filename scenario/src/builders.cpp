#include "teleop/scenario/builders.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>

namespace teleop::scenario {

control::PantographGeometry map_geometry(const MapSpec& m) noexcept {
  return {m.a1_m, m.a2_m, m.a3_m, m.a4_m, m.a5_m};
}

namespace {

// Function j's DOB cutoff (0: none): what the file gives, else the smallest
// DOB cutoff of the manipulators it involves.
double function_dob_cutoff(const Scenario& s, std::size_t j) {
  if (s.observer_space != ObserverSpace::function) return 0.0;
  const control::FunctionConfig& f = s.functions.at(j);
  if (f.dob_cutoff_rad_s > 0.0) return f.dob_cutoff_rad_s;
  // The smallest of the manipulators the function involves: its row's
  // nonzero coefficients and its maps' joints.
  std::vector<bool> in_row(s.manipulators.size(), false);
  for (std::size_t i = 0; i < f.coefficients.size() && i < in_row.size(); ++i) {
    in_row[i] = f.coefficients[i] != 0.0;
  }
  if (j < s.function_maps.size()) {
    for (const MapSpec& m : s.function_maps[j]) {
      for (const std::size_t q : m.joints) {
        if (q < in_row.size()) in_row[q] = true;
      }
    }
  }
  double g = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < in_row.size(); ++i) {
    if (in_row[i]) g = std::min(g, s.manipulators[i].observer.dob_cutoff_rad_s);
  }
  return std::isfinite(g) ? g : 0.0;
}

}  // namespace

std::vector<control::FunctionConfig> function_configs(const Scenario& s) {
  std::vector<control::FunctionConfig> out = s.functions;
  for (std::size_t j = 0; j < out.size() && j < s.function_maps.size(); ++j) {
    for (const MapSpec& m : s.function_maps[j]) {
      out[j].maps.push_back(
          {std::make_shared<const control::PantographTipMap>(map_geometry(m), m.axis), m.joints,
           m.coefficient, m.min_manipulability});
    }
  }
  for (std::size_t j = 0; j < out.size(); ++j) out[j].dob_cutoff_rad_s = function_dob_cutoff(s, j);
  return out;
}

control::NodeConfig node_config(const Scenario& s, std::size_t i) {
  const ManipulatorSpec& m = s.manipulators.at(i);
  control::NodeConfig c;
  c.nominal = m.nominal;
  c.cutoffs = m.observer;
  c.period_s = s.inner_period();
  c.current_limit_A = m.current_limit_A;
  c.initial_position_m = m.initial_position_m;
  c.coordinator_compensates = s.observer_space == ObserverSpace::function;
  return c;
}

control::NodeSafetyConfig node_safety_config(const Scenario& s, std::size_t i) {
  const ManipulatorSpec& m = s.manipulators.at(i);
  // The shared settings as the scenario holds them, then this node's own.
  control::NodeSafetyConfig c{s.safety, m.role == Role::master, m.nominal.mass_kg};
  c.workspace_min_m = m.workspace_min_m.value_or(s.safety.workspace_min_m);
  c.workspace_max_m = m.workspace_max_m.value_or(s.safety.workspace_max_m);
  c.period_s = s.inner_period();
  return c;
}

std::vector<control::PhaseConfig> phase_configs(const Scenario& s) {
  std::vector<control::PhaseConfig> out;
  for (const PhaseSpec& ph : s.phases) {
    control::PhaseConfig c;
    c.name = ph.name;
    c.ramp_s = ph.ramp_s;
    c.keep_offset = ph.keep_offset;
    for (const std::string& f : ph.functions) c.functions.push_back(s.find_function(f).value());
    if (ph.when) {
      c.start = s.when_trigger(ph.when->signal).value();  // validated at load
      c.start.above = ph.when->above.has_value();
      c.start.value = ph.when->above ? *ph.when->above : ph.when->below.value();
    } else {
      c.start = {control::PhaseTrigger::Source::time, 0, true, ph.at_s.value_or(0.0)};
    }
    out.push_back(std::move(c));
  }
  return out;
}

double max_command_accel(const Scenario& s, std::size_t i) {
  // The largest |a_i| any phase's T⁻¹ makes of the functions' limits.
  std::vector<std::vector<std::size_t>> sets;
  if (s.phases.empty()) {
    sets.emplace_back();
    for (std::size_t j = 0; j < s.functions.size(); ++j) sets.back().push_back(j);
  }
  for (const control::PhaseConfig& p : phase_configs(s)) sets.push_back(p.functions);
  double worst = 0.0;
  const std::vector<control::FunctionConfig> functions = function_configs(s);
  for (const auto& set : sets) {
    std::vector<control::FunctionConfig> rows;
    for (const std::size_t j : set) {
      if (!functions[j].maps.empty()) return std::numeric_limits<double>::infinity();
      rows.push_back(functions[j]);
    }
    const control::FunctionSpace fs = control::build_function_space(rows, s.manipulators.size());
    // A function-space DOB adds its estimate, clamped to the same limit.
    const double shares = s.observer_space == ObserverSpace::function ? 2.0 : 1.0;
    double sum = 0.0;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      sum += std::abs(fs.T_inv(static_cast<int>(i), static_cast<int>(r))) *
             rows[r].controller.limit * shares;
    }
    worst = std::max(worst, sum);
  }
  return worst;
}

std::vector<control::TipWorkspace> tip_workspaces(const Scenario& s) {
  std::vector<control::TipWorkspace> out;
  for (const MechanismModel& m : mechanism_models(s)) {
    if (!m.workspace) continue;
    const WorkspaceSpec& w = *m.workspace;
    out.push_back({m.geometry, m.theta1, m.theta5, w.x_min_m, w.x_max_m, w.y_min_m, w.y_max_m,
                   s.safety.wall_stiffness_per_s2, s.safety.wall_damping_per_s});
  }
  return out;
}

control::FunctionCoordinator make_coordinator(const Scenario& s) {
  const auto pair = bilateral_pair(s);
  const int master = pair ? static_cast<int>(pair->master) : -1;
  const int slave = pair ? static_cast<int>(pair->slave) : -1;
  control::FunctionCoordinator c(function_configs(s), s.manipulators.size(), s.period_s, master,
                                 slave, phase_configs(s));
  c.set_switch_rate(s.safety.reengage_rate_m_per_s);
  if (s.safety.limits) {
    c.set_force_limit(s.safety.force_limit_N);
    c.set_tip_workspaces(tip_workspaces(s));
  }
  return c;
}

NodeActuation actuate_node(control::NodeController& node, control::NodeSafety& safety, double t_s,
                           double command_age_s, bool hold_requested, double a_cmd,
                           std::uint32_t command_limits,
                           const control::NodeEstimate& estimate) noexcept {
  // With the DOBs in function space the command holds the coordinator's
  // compensation: the node's law (M_n a + F̂_dis)/K_tn gets a − F̂_dis/M_n,
  // which makes the current M_n a/K_tn while ACTIVE, and HOLD (the node's
  // own DOB compensating) blends from it without a step.
  const double own_share = node.config().coordinator_compensates
                               ? estimate.fhat_dis_N / node.config().nominal.mass_kg
                               : 0.0;
  const control::SafetyDecision d =
      safety.step(t_s, command_age_s, hold_requested, a_cmd - own_share, estimate);
  NodeActuation out;
  out.mode = d.mode;
  out.accel_m_s2 = d.zero_current ? 0.0 : d.accel_m_s2 + own_share;
  out.current_A = d.zero_current ? node.actuate_zero() : node.actuate(d.accel_m_s2);
  out.limits = d.limits | command_limits;
  if (std::abs(out.current_A) >= node.config().current_limit_A)
    out.limits |= control::limit_current;
  return out;
}

NodeActuation inner_step(control::NodeController& node, control::NodeSafety& safety, double t_s,
                         double command_age_s, const HeldCommand& held, double measured_position,
                         double applied_current_A) noexcept {
  const control::NodeEstimate e = node.observe(measured_position, applied_current_A);
  return actuate_node(node, safety, t_s, command_age_s, held.hold_requested, held.accel_m_s2,
                      held.limits, e);
}

int mujoco_substeps(const Scenario& s) noexcept {
  return std::max(1, s.plant_substeps / s.inner_steps());
}

std::vector<control::HandForce> local_hands(const Scenario& s,
                                            const std::vector<std::size_t>& subset) {
  std::vector<control::HandForce> out;
  for (const HandSpec& h : s.hands) {
    int on = control::HandForce::kOnLoad;
    if (h.manipulator) {
      const auto local = std::find(subset.begin(), subset.end(), *h.manipulator);
      if (local == subset.end()) continue;  // another plant_sim simulates it
      on = static_cast<int>(local - subset.begin());
    } else if (!s.load) {
      continue;
    }
    out.push_back({on, h.force, h.from_s, h.to_s});
  }
  return out;
}

std::vector<std::size_t> all_manipulators(const Scenario& s) {
  std::vector<std::size_t> all(s.manipulators.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return all;
}

control::PlantConfig plant_config(const Scenario& s, const std::vector<std::size_t>& subset) {
  control::PlantConfig c;
  c.period_s = s.inner_period();
  c.substeps = s.plant_substeps;  // per inner period
  for (std::size_t local = 0; local < subset.size(); ++local) {
    const ManipulatorSpec& m = s.manipulators.at(subset[local]);
    c.manipulators.push_back({m.plant,
                              m.initial_position_m,
                              m.encoder_resolution_m,
                              {m.mount.origin_m, m.mount.direction},
                              m.brake_damping_Ns_per_m});
    if (s.op && s.op->manipulator == subset[local]) {
      c.operator_on = local;
      c.op = {s.op->stiffness_N_per_m, s.op->damping_Ns_per_m, s.op->intent};
    }
    if (s.environment && s.environment->manipulator == subset[local]) {
      c.environment_on = local;
      c.environment = {s.environment->stiffness_N_per_m, s.environment->damping_Ns_per_m,
                       s.environment->obstacle};
    }
  }
  if (s.load) {
    // The load touches every manipulator: one plant simulates them all.
    if (subset.size() != s.manipulators.size()) {
      throw std::invalid_argument(
          "the scenario's load couples every manipulator: simulate them all in one plant_sim "
          "(no --manipulators)");
    }
    c.load = control::LoadModel{s.load->mass_kg, s.load->width_m, s.load->stiffness_N_per_m,
                                s.load->damping_Ns_per_m, s.load->initial_position_m};
  }
  c.hands = local_hands(s, subset);
  return c;
}

control::TipLoads tip_loads(const MechanismSpec& m) {
  control::TipLoads loads;
  if (m.op) {
    loads.op = control::TipOperator{m.op->stiffness_N_per_m, m.op->damping_Ns_per_m, m.op->intent_x,
                                    m.op->intent_y};
  }
  if (m.wall) {
    const TipWallSpec& w = *m.wall;
    const double norm = std::hypot(w.normal_x, w.normal_y);
    loads.wall = control::TipWall{w.stiffness_N_per_m,
                                  w.damping_Ns_per_m,
                                  {w.x_m, w.y_m},
                                  norm > 0.0 ? w.normal_x / norm : 0.0,
                                  norm > 0.0 ? w.normal_y / norm : 0.0};
  }
  return loads;
}

MechanismSpec model_mechanism(const PlantSpec& p) {
  return {std::filesystem::path(p.model_path).stem().string(), p.model, p.model_path, {}, {}, {}};
}

std::vector<MechanismSpec> mechanisms_of(const Scenario& s) {
  if (!s.plant.mechanisms.empty() || s.plant.model_path.empty()) return s.plant.mechanisms;
  return {model_mechanism(s.plant)};
}

control::MujocoJointPlantConfig mujoco_config(const Scenario& s) {
  return mujoco_config(s, all_manipulators(s));
}

// The mechanisms a subset drives whole, renumbered in their order (every
// mechanism, as it is, for the whole scenario: one that no manipulator
// drives is the plant's error to report); a mechanism the subset drives in
// part is an error (its motors move together).
std::vector<std::size_t> whole_mechanisms(const Scenario& s, const std::vector<std::size_t>& subset,
                                          std::size_t count) {
  std::vector<std::size_t> local(count, count);  // mechanism → local index
  if (subset == all_manipulators(s)) {
    for (std::size_t k = 0; k < count; ++k) local[k] = k;
    return local;
  }
  std::vector<std::size_t> kept;
  for (std::size_t i : subset) {
    const std::size_t k = s.manipulators.at(i).mechanism;
    if (k < count && local[k] == count) {
      local[k] = kept.size();
      kept.push_back(k);
    }
  }
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    const std::size_t k = s.manipulators[i].mechanism;
    const bool in = std::find(subset.begin(), subset.end(), i) != subset.end();
    if (k < count && local[k] != count && !in) {
      throw std::invalid_argument("manipulator " + s.manipulators[i].id +
                                  " drives a mechanism of this plant_sim: a mujoco plant "
                                  "simulates whole mechanisms (give all of its manipulators)");
    }
  }
  return local;
}

control::MujocoJointPlantConfig mujoco_config(const Scenario& s,
                                              const std::vector<std::size_t>& subset) {
  control::MujocoJointPlantConfig c;
  c.period_s = s.inner_period();
  c.substeps = mujoco_substeps(s);
  const std::vector<MechanismSpec> mechanisms = mechanisms_of(s);
  const std::vector<std::size_t> local = whole_mechanisms(s, subset, mechanisms.size());
  std::vector<std::size_t> order(mechanisms.size(), mechanisms.size());
  for (std::size_t k = 0; k < mechanisms.size(); ++k) {
    if (local[k] < mechanisms.size()) order[local[k]] = k;
  }
  for (const std::size_t k : order) {
    if (k == mechanisms.size()) break;
    const MechanismSpec& m = mechanisms[k];
    c.mechanisms.push_back({m.name, m.model_path, {}, tip_loads(m)});
  }
  for (const std::size_t i : subset) {
    const ManipulatorSpec& m = s.manipulators.at(i);
    const control::ManipulatorParams& p = m.plant;
    const std::size_t k = m.mechanism < local.size() ? local[m.mechanism] : m.mechanism;
    c.joints.push_back({m.actuator, p.force_constant_N_per_A, p.viscous_friction_Ns_per_m,
                        p.coulomb_friction_N, p.mass_kg, m.brake_damping_Ns_per_m,
                        m.initial_position_m, m.encoder_resolution_m, k});
  }
  c.hands = local_hands(s, subset);
  return c;
}

std::vector<MechanismModel> mechanism_models(const Scenario& s) {
  if (s.plant.engine != PlantEngine::mujoco || s.plant.kind == MechanismKind::platform) return {};
  const control::MujocoJointPlant plant(mujoco_config(s));
  const std::vector<MechanismSpec> specs = mechanisms_of(s);
  std::vector<MechanismModel> out;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    std::optional<std::size_t> motor[2];
    for (std::size_t i = 0; i < plant.size(); ++i) {
      if (plant.mechanism_of(i) == k) motor[plant.drives_theta5(i) ? 1 : 0] = i;
    }
    if (!motor[0] || !motor[1]) continue;
    out.push_back({specs[k].name, plant.mechanism(k).geometry(), tip_loads(specs[k]),
                   specs[k].workspace, *motor[0], *motor[1]});
  }
  return out;
}

control::MujocoPlatformConfig platform_config(const Scenario& s) {
  return platform_config(s, all_manipulators(s));
}

control::MujocoPlatformConfig platform_config(const Scenario& s,
                                              const std::vector<std::size_t>& subset) {
  if (subset != all_manipulators(s)) {
    throw std::invalid_argument(
        "the platform couples its legs: simulate them all in one plant_sim (no --manipulators)");
  }
  control::MujocoPlatformConfig c;
  c.model_path = s.plant.model_path;
  c.period_s = s.inner_period();
  c.substeps = mujoco_substeps(s);
  for (const ManipulatorSpec& m : s.manipulators) {
    const control::ManipulatorParams& p = m.plant;
    c.legs.push_back({m.actuator, p.force_constant_N_per_A, p.viscous_friction_Ns_per_m,
                      p.coulomb_friction_N, p.mass_kg, m.brake_damping_Ns_per_m,
                      m.encoder_resolution_m});
  }
  if (s.plant.platform_load) {
    const PlatformLoadSpec& l = *s.plant.platform_load;
    c.load = {l.force_z_N, l.torque_x_Nm, l.torque_y_Nm};
  }
  c.hands = local_hands(s, subset);
  return c;
}

std::optional<std::array<double, 9>> platform_pose_map(const Scenario& s) {
  if (s.plant.engine != PlantEngine::mujoco || s.plant.kind != MechanismKind::platform) {
    return std::nullopt;
  }
  return control::MujocoPlatformPlant(platform_config(s)).pose_from_extensions();
}

std::unique_ptr<control::Plant> make_plant(const Scenario& s,
                                           const std::vector<std::size_t>& subset) {
  if (s.plant.engine == PlantEngine::rk4) {
    return std::make_unique<control::PlantSimulator>(plant_config(s, subset));
  }
  if (s.plant.kind == MechanismKind::platform) {
    return std::make_unique<control::MujocoPlatformPlant>(platform_config(s, subset));
  }
  return std::make_unique<control::MujocoJointPlant>(mujoco_config(s, subset));
}

}  // namespace teleop::scenario
