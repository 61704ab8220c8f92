#include "teleop/runtime/system.hpp"

#include <cmath>

namespace teleop::runtime {

control::NodeConfig node_config(const Scenario& s, std::size_t i) {
  const ManipulatorSpec& m = s.manipulators.at(i);
  control::NodeConfig c;
  c.nominal = m.nominal;
  c.cutoffs = m.observer;
  c.period_s = s.period_s;
  c.current_limit_A = m.current_limit_A;
  c.initial_position_m = m.initial_position_m;
  return c;
}

control::NodeSafetyConfig node_safety_config(const Scenario& s, std::size_t i) {
  const SafetySpec& f = s.safety;
  control::NodeSafetyConfig c;
  c.watchdog = f.watchdog;
  c.hold_after_s = f.hold_after_s;
  c.safe_after_s = f.safe_after_s;
  c.master = s.manipulators.at(i).role == Role::master;
  c.hold_kp_per_s2 = f.hold_stiffness_per_s2;
  c.hold_kd_per_s = f.hold_damping_per_s;
  c.ramp_s = f.ramp_s;
  c.limits = f.limits;
  c.workspace_min_m = s.manipulators.at(i).workspace_min_m.value_or(f.workspace_min_m);
  c.workspace_max_m = s.manipulators.at(i).workspace_max_m.value_or(f.workspace_max_m);
  c.velocity_max_m_per_s = f.velocity_max_m_per_s;
  c.wall_kp_per_s2 = f.wall_stiffness_per_s2;
  c.wall_kd_per_s = f.wall_damping_per_s;
  c.nominal_mass_kg = s.manipulators.at(i).nominal.mass_kg;
  return c;
}

double max_command_accel(const Scenario& s, std::size_t i) {
  const control::FunctionSpace fs = control::build_function_space(s.functions, s.manipulators.size());
  double sum = 0.0;
  for (std::size_t j = 0; j < s.functions.size(); ++j) {
    sum += std::abs(fs.T_inv(static_cast<int>(i), static_cast<int>(j))) * s.functions[j].controller.limit;
  }
  return sum;
}

control::FunctionCoordinator make_coordinator(const Scenario& s) {
  const TraceLayout layout = make_trace_layout(s);
  const int master = layout.bilateral ? static_cast<int>(layout.master) : -1;
  const int slave = layout.bilateral ? static_cast<int>(layout.slave) : -1;
  control::FunctionCoordinator c(s.functions, s.manipulators.size(), s.period_s, master, slave);
  if (s.safety.limits) c.set_force_limit(s.safety.force_limit_N);
  return c;
}

NodeActuation actuate_node(control::NodeController& node, control::NodeSafety& safety, double t_s,
                           double command_age_s, bool hold_requested, double a_cmd,
                           std::uint32_t command_limits,
                           const control::NodeEstimate& estimate) noexcept {
  const control::SafetyDecision d =
      safety.step(t_s, command_age_s, hold_requested, a_cmd, estimate);
  NodeActuation out;
  out.mode = d.mode;
  out.accel_m_s2 = d.zero_current ? 0.0 : d.accel_m_s2;
  out.current_A = d.zero_current ? node.actuate_zero() : node.actuate(d.accel_m_s2);
  out.limits = d.limits | command_limits;
  if (std::abs(out.current_A) >= node.config().current_limit_A) out.limits |= control::limit_current;
  return out;
}

std::vector<std::size_t> all_manipulators(const Scenario& s) {
  std::vector<std::size_t> all(s.manipulators.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return all;
}

control::PlantConfig plant_config(const Scenario& s, const std::vector<std::size_t>& subset) {
  control::PlantConfig c;
  c.period_s = s.period_s;
  c.substeps = s.plant_substeps;
  for (std::size_t local = 0; local < subset.size(); ++local) {
    const ManipulatorSpec& m = s.manipulators.at(subset[local]);
    c.manipulators.push_back({m.plant, m.initial_position_m, m.encoder_resolution_m});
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
  return c;
}

void record_truth(const control::PlantSimulator& plant, std::size_t local, std::size_t global,
                  double t_s, TickRecord& r) noexcept {
  const control::PlantTruthSample truth = plant.truth(local, t_s);
  r.x[global] = truth.x_m;
  r.v[global] = truth.v_m_s;
  if (truth.has_operator) {
    r.has_operator = true;
    r.x_h = truth.op.x_h_m;
    r.f_op = truth.op.f_op_N;
  }
  if (truth.has_environment) {
    r.has_environment = true;
    r.x_e = truth.env.x_e_m;
    r.f_env = truth.env.f_env_N;
    r.contact = truth.env.contact;
  }
}

InProcessResult run_inprocess(const Scenario& s, const InProcessOptions& options,
                              const std::function<void(const TickRecord&)>& sink) {
  const std::size_t n = s.manipulators.size();
  const std::vector<std::size_t> all = all_manipulators(s);
  control::PlantSimulator plant(plant_config(s, all));
  std::vector<control::NodeController> nodes;
  std::vector<control::NodeSafety> safety;
  nodes.reserve(n);
  safety.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    nodes.emplace_back(node_config(s, i));
    safety.emplace_back(node_safety_config(s, i));
  }
  std::array<control::NodeEstimate, kMaxManipulators> estimates{};
  control::FunctionCoordinator coordinator = make_coordinator(s);
  control::CoordinatorOutput out = coordinator.make_output();

  const std::uint64_t total = options.ticks ? options.ticks : s.ticks();
  const std::uint64_t progress_every = total / 100 + 1;
  const int ni = static_cast<int>(n);
  control::Vec x(ni), v(ni), f(ni);
  std::array<double, kMaxManipulators> current{};
  TickRecord r;
  InProcessResult result;

  for (std::uint64_t k = 0; k < total; ++k) {
    if (options.stop && options.stop->load(std::memory_order_relaxed)) {
      result.interrupted = true;
      break;
    }
    const double t = static_cast<double>(k) * s.period_s;
    for (std::size_t i = 0; i < n; ++i) {
      // The plant held exactly the commanded current: the applied current
      // the distributed plant reports is the same double.
      const control::NodeEstimate e = nodes[i].observe(plant.measured_position(i), current[i]);
      estimates[i] = e;
      const int ii = static_cast<int>(i);
      x(ii) = e.x_m;
      v(ii) = e.v_m_s;
      f(ii) = e.fhat_ext_N;
      r.fhat[i] = e.fhat_ext_N;
      r.fdis[i] = e.fhat_dis_N;
    }
    coordinator.step(t, x, v, f, out);
    for (std::size_t i = 0; i < n; ++i) {
      const int ii = static_cast<int>(i);
      // In process every command is fresh (age 0) and no HOLD is requested.
      const NodeActuation act = actuate_node(nodes[i], safety[i], t, 0.0, false, out.a(ii),
                                             out.force_limited ? control::limit_force : 0u,
                                             estimates[i]);
      current[i] = act.current_A;
      r.current[i] = act.current_A;
      r.accel[i] = act.accel_m_s2;
      r.mode[i] = static_cast<std::uint8_t>(act.mode);
      r.limits[i] = act.limits;
      r.eps[i] = out.eps(ii);
    }
    r.tick = k;
    r.t_s = t;
    r.eps_x = out.eps_x;
    r.eps_f = out.eps_f;
    for (std::size_t i = 0; i < n; ++i) record_truth(plant, i, i, t, r);
    sink(r);
    plant.advance(t, current.data());
    result.ticks = k + 1;
    if (options.progress && (k + 1) % progress_every == 0) options.progress(k + 1, total);
  }
  if (options.progress) options.progress(result.ticks, total);
  return result;
}

}  // namespace teleop::runtime
