#include "teleop/record/metrics.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "teleop/scenario/builders.hpp"

namespace teleop::record {

std::string_view error_unit(control::FunctionKind kind, bool revolute) noexcept {
  if (kind == control::FunctionKind::position) return revolute ? "rad" : "m";
  return revolute ? "N·m" : "N";
}

namespace {

// A function in joint units: a row on revolute joints only, without maps
// (a map's value is a task coordinate, m).
bool in_joint_units(const Scenario& s, const control::FunctionConfig& f,
                    const std::vector<scenario::MapSpec>& maps) noexcept {
  if (!maps.empty()) return false;
  bool any = false;
  for (std::size_t i = 0; i < f.coefficients.size() && i < s.manipulators.size(); ++i) {
    if (f.coefficients[i] == 0.0) continue;
    if (s.manipulators[i].joint != scenario::Joint::revolute) return false;
    any = true;
  }
  return any;
}

}  // namespace

MetricsAccumulator::MetricsAccumulator(const Scenario& s, const TraceLayout& layout)
    : layout_(layout), settle_s_(s.settle_s), period_s_(s.period_s) {
  if (layout.link) link_.emplace(s, layout);
  if (s.phases.empty()) {
    in_phase_.emplace_back();
    in_phase_.back().fill(true);
    keeps_offset_.push_back(false);
  }
  for (const scenario::PhaseSpec& ph : s.phases) {
    std::array<bool, kMaxManipulators> has{};
    for (const std::string& f : ph.functions) {
      if (const auto j = s.find_function(f); j && *j < has.size()) has[*j] = true;
    }
    in_phase_.push_back(has);
    keeps_offset_.push_back(ph.keep_offset);
  }
  if (s.op) operator_on_ = s.op->manipulator;
  if (s.environment) environment_on_ = s.environment->manipulator;
  std::vector<std::size_t> position_rows, force_rows;
  for (const control::FunctionConfig& f : scenario::function_configs(s)) {
    FunctionState state;
    state.config = f;
    for (std::size_t i = 0; i < f.coefficients.size() && i < state.coefficients.size(); ++i) {
      state.coefficients[i] = f.coefficients[i];
    }
    // The pair's position relation is a row on both of them (a row on one
    // alone, such as a clutch's hold, relates nothing).
    if (f.kind == control::FunctionKind::position &&
        (!layout_.bilateral ||
         (state.coefficients[layout_.master] != 0.0 && state.coefficients[layout_.slave] != 0.0))) {
      position_rows.push_back(functions_.size());
    }
    if (f.kind == control::FunctionKind::force) force_rows.push_back(functions_.size());
    functions_.push_back(std::move(state));
  }
  if (layout_.bilateral && position_rows.size() == 1 &&
      functions_[position_rows[0]].coefficients[layout_.master] != 0.0) {
    position_row_ = position_rows[0];
  }
  if (layout_.bilateral && force_rows.size() == 1 &&
      functions_[force_rows[0]].coefficients[layout_.slave] != 0.0) {
    force_row_ = force_rows[0];
  }
  // With function rows but no force row (a virtual object in its place),
  // f_op + f_env = 0 is no relation the control keeps: no force error.
  judge_force_ = !force_rows.empty();
  // Two arms holding a load are no master and slave whose positions
  // should agree: without one position row to judge them by, there is no
  // position relation (the per-function errors say how each row did).
  judge_position_ = !s.load || position_row_.has_value();
  std::vector<std::size_t> held, walled;
  for (std::size_t k = 0; k < layout_.mechanisms.size(); ++k) {
    if (layout_.mechanisms[k].model.loads.op) held.push_back(k);
    if (layout_.mechanisms[k].model.loads.wall) walled.push_back(k);
  }
  if (held.size() == 1 && walled.size() == 1 && held[0] != walled[0]) {
    task_pair_ = TaskPair{held[0], walled[0]};
  }
}

MetricsAccumulator::Row MetricsAccumulator::external_forces(const TickRecord& r) const noexcept {
  Row f{};
  if (r.has_operator && operator_on_) f[*operator_on_] += r.f_op;
  if (r.has_environment && environment_on_) f[*environment_on_] += r.f_env;
  for (std::size_t i = 0; i < layout_.n; ++i) f[i] += r.f_hand[i] + r.f_load[i];
  return f;
}

namespace {

// A function's reference value at t (0 where a tip path is undefined: a
// validated scenario's never is).
double reference_value(const control::FunctionConfig& f, double t_s) noexcept {
  const std::optional<control::SignalSample> r = control::reference_at(f, t_s);
  return r ? r->value : 0.0;
}

double row_dot(const std::array<double, kMaxManipulators>& row, const double* values,
               std::size_t n) noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += row[i] * values[i];
  return sum;
}

// A position function's value T_j x + Σ c ζ(q) at the true positions (a map
// undefined there adds 0).
double position_value(const control::FunctionConfig& c,
                      const std::array<double, kMaxManipulators>& row, const double* x,
                      std::size_t n) noexcept {
  double sum = row_dot(row, x, n);
  for (const control::MapTerm& m : c.maps) {
    std::array<double, control::MapEval::kMaxJoints> q{}, qdot{};
    const std::size_t joints = std::min(m.joints.size(), q.size());
    for (std::size_t k = 0; k < joints; ++k) q[k] = x[m.joints[k]];
    control::MapEval e;
    if (m.map->evaluate({q.data(), joints}, {qdot.data(), joints}, e)) {
      sum += m.coefficient * e.value;
    }
  }
  return sum;
}

// A force function's value T_j F + Σ c F_map, F_map the force along the
// map's coordinate that its joints' torques balance (0 where undefined).
double force_value(const control::FunctionConfig& c,
                   const std::array<double, kMaxManipulators>& row, const double* force,
                   const double* x, std::size_t n) noexcept {
  double sum = row_dot(row, force, n);
  for (const control::MapTerm& m : c.maps) {
    std::array<double, control::MapEval::kMaxJoints> q{}, tau{};
    const std::size_t joints = std::min(m.joints.size(), q.size());
    for (std::size_t k = 0; k < joints; ++k) {
      q[k] = x[m.joints[k]];
      tau[k] = force[m.joints[k]];
    }
    double f = 0.0;
    if (m.map->task_force({q.data(), joints}, {tau.data(), joints}, f)) sum += m.coefficient * f;
  }
  return sum;
}

// The force along the tip's x and y that joint torques τ balance, F = J⁻ᵀ τ
// (PantographTipMap::task_force; nullopt where J is singular).
std::optional<control::PlanarForce> tip_force(const scenario::MechanismModel& m,
                                              const TickRecord& r,
                                              const std::array<double, kMaxManipulators>& tau) {
  const double q[2] = {r.x[m.theta1], r.x[m.theta5]};
  const double t[2] = {tau[m.theta1], tau[m.theta5]};
  control::PlanarForce f;
  if (!control::PantographTipMap(m.geometry, control::TipAxis::x).task_force(q, t, f.x_N) ||
      !control::PantographTipMap(m.geometry, control::TipAxis::y).task_force(q, t, f.y_N)) {
    return std::nullopt;
  }
  return f;
}

}  // namespace

void MetricsAccumulator::add_function(FunctionState& f, const TickRecord& r, const Row& force,
                                      bool judged) const noexcept {
  const std::size_t n = layout_.n;
  const control::FunctionConfig& c = f.config;
  std::optional<double> error;
  double at = r.t_s;
  switch (c.kind) {
    case control::FunctionKind::position:
      error =
          position_value(c, f.coefficients, r.x.data(), n) - reference_value(c, r.t_s) - f.offset;
      break;
    case control::FunctionKind::force:
      error =
          force_value(c, f.coefficients, force.data(), r.x.data(), n) - reference_value(c, r.t_s);
      break;
    case control::FunctionKind::impedance: {
      // The residual at the middle one of three consecutive ticks.
      const double eps = row_dot(f.coefficients, r.x.data(), n);
      const double rate = row_dot(f.coefficients, r.v.data(), n);
      if (f.seen >= 2) {
        const control::ControllerConfig& k = c.controller;
        const double accel = (rate - f.rate[1]) / (r.t_s - f.t[1]);
        error = k.virtual_mass_kg * accel + k.virtual_damping_Ns_per_m * f.rate[0] +
                k.virtual_stiffness_N_per_m * (f.eps[0] - k.rest) - f.force[0];
        at = f.t[0];
      }
      f.t = {r.t_s, f.t[0]};
      f.eps = {eps, f.eps[0]};
      f.rate = {rate, f.rate[0]};
      f.force = {row_dot(f.coefficients, force.data(), n), f.force[0]};
      f.seen = std::min(f.seen + 1, 2);
      break;
    }
  }
  if (!judged || !error || at < settle_s_) return;
  ++f.count;
  const double control = row_dot(f.coefficients, r.current.data(), n);
  f.control_sq += control * control;
  f.sq += *error * *error;
  f.max = std::max(f.max, std::abs(*error));
}

void MetricsAccumulator::enter_phase(std::size_t from, std::size_t to,
                                     const TickRecord& r) noexcept {
  if (from >= in_phase_.size() || to >= in_phase_.size()) return;
  for (std::size_t j = 0; j < functions_.size(); ++j) {
    FunctionState& f = functions_[j];
    if (f.config.kind != control::FunctionKind::position || !in_phase_[to][j] ||
        in_phase_[from][j]) {
      continue;
    }
    f.offset = keeps_offset_[to] ? position_value(f.config, f.coefficients, r.x.data(), layout_.n) -
                                       reference_value(f.config, r.t_s)
                                 : 0.0;
  }
}

void MetricsAccumulator::add(const TickRecord& r) noexcept {
  ++ticks_;
  if (link_) link_->add(r);
  if (r.singular) ++singular_ticks_;
  const std::size_t n = layout_.n;
  bool fin = std::isfinite(r.t_s) && std::isfinite(r.eps_x) && std::isfinite(r.eps_f);
  for (std::size_t i = 0; i < n; ++i) {
    fin = fin && std::isfinite(r.x[i]) && std::isfinite(r.v[i]) && std::isfinite(r.fhat[i]) &&
          std::isfinite(r.fdis[i]) && std::isfinite(r.current[i]) && std::isfinite(r.accel[i]) &&
          std::isfinite(r.eps[i]);
  }
  fin = fin && (!r.has_operator || (std::isfinite(r.x_h) && std::isfinite(r.f_op)));
  fin = fin && (!r.has_environment || (std::isfinite(r.x_e) && std::isfinite(r.f_env)));
  finite_ = finite_ && fin;

  if (spans_.empty() || spans_.back().phase != r.phase) {
    if (!spans_.empty()) {
      spans_.back().end_s = r.t_s;
      enter_phase(spans_.back().phase, r.phase, r);
    }
    spans_.push_back({r.phase, r.tick, r.t_s, r.t_s});
  }
  last_t_ = r.t_s;
  const std::size_t phase = r.phase < in_phase_.size() ? r.phase : 0;
  Row force = external_forces(r);
  std::array<MechanismTick, kMaxManipulators> mech{};
  for (std::size_t k = 0; k < layout_.mechanisms.size() && k < mech.size(); ++k) {
    const scenario::MechanismModel& m = layout_.mechanisms[k].model;
    mech[k] = mechanism_tick(m, r);
    force[m.theta1] += mech[k].tau[0];
    force[m.theta5] += mech[k].tau[1];
  }
  for (std::size_t j = 0; j < functions_.size(); ++j) {
    // A function is judged while it is in force (an impedance row keeps
    // its last ticks either way, for its central difference).
    if (in_phase_[phase][j] || functions_[j].config.kind == control::FunctionKind::impedance) {
      add_function(functions_[j], r, force, in_phase_[phase][j]);
    }
  }
  if (r.has_environment) peak_force_ = std::max(peak_force_, std::abs(r.f_env));
  if (layout_.bilateral && r.t_s >= settle_s_) add_bilateral(r, force, in_phase_[phase]);
  if (task_pair_ && r.t_s >= settle_s_) {
    add_task_pair(r, mech[task_pair_->master], mech[task_pair_->slave]);
  }
}

void MetricsAccumulator::add_task_pair(const TickRecord& r, const MechanismTick& master,
                                       const MechanismTick& slave) noexcept {
  if (!master.valid || !slave.valid) return;
  const double p[2] = {master.tip.p.x_m, master.tip.p.y_m};
  for (int a = 0; a < 2; ++a) {
    tip_min_[a] = settled_ == 0 ? p[a] : std::min(tip_min_[a], p[a]);
    tip_max_[a] = settled_ == 0 ? p[a] : std::max(tip_max_[a], p[a]);
  }
  ++settled_;
  ++position_ticks_;
  const double e = std::hypot(p[0] - slave.tip.p.x_m, p[1] - slave.tip.p.y_m);
  pos_sq_ += e * e;
  pos_max_ = std::max(pos_max_, e);
  const control::PlanarForce& env = slave.forces.f_env;
  peak_force_ = std::max(peak_force_, std::hypot(env.x_N, env.y_N));
  if (!slave.forces.contact) return;
  ++contact_;
  ++force_ticks_;
  const control::PlanarForce& op = master.forces.f_op;
  const double fe = std::hypot(op.x_N + env.x_N, op.y_N + env.y_N);
  force_sq_ += fe * fe;
  const scenario::MechanismModel& s = layout_.mechanisms[task_pair_->slave].model;
  if (const auto fhat = tip_force(s, r, r.fhat)) {
    const double re = std::hypot(fhat->x_N - env.x_N, fhat->y_N - env.y_N);
    rfob_sq_ += re * re;
  }
}

void MetricsAccumulator::add_bilateral(
    const TickRecord& r, const Row& force,
    const std::array<bool, kMaxManipulators>& in_force) noexcept {
  const std::size_t n = layout_.n;
  const double xm = r.x[layout_.master];
  double e = xm - r.x[layout_.slave];
  if (position_row_) {
    const FunctionState& p = functions_[*position_row_];
    e = (row_dot(p.coefficients, r.x.data(), n) - reference_value(p.config, r.t_s) - p.offset) /
        p.coefficients[layout_.master];
  }
  if (settled_ == 0) {
    xm_min_ = xm_max_ = xm;
  }
  ++settled_;
  // The position relation is judged while its row is in force (not while
  // clutched, say).
  if (!position_row_ || in_force[*position_row_]) {
    ++position_ticks_;
    pos_sq_ += e * e;
    pos_max_ = std::max(pos_max_, std::abs(e));
  }
  xm_min_ = std::min(xm_min_, xm);
  xm_max_ = std::max(xm_max_, xm);
  if (!r.contact) return;
  ++contact_;
  const double re = r.fhat[layout_.slave] - r.f_env;
  rfob_sq_ += re * re;
  // The force relation is judged while its row is in force.
  if (!force_row_ || in_force[*force_row_]) {
    ++force_ticks_;
    double fe = (r.has_operator ? r.f_op : 0.0) + r.f_env;
    if (force_row_) {
      const FunctionState& f = functions_[*force_row_];
      fe = (row_dot(f.coefficients, force.data(), n) - reference_value(f.config, r.t_s)) /
           f.coefficients[layout_.slave];
    }
    force_sq_ += fe * fe;
  }
}

Metrics MetricsAccumulator::result() const {
  Metrics m;
  m.ticks = ticks_;
  m.singular_ticks = singular_ticks_;
  m.finite = finite_;
  if (link_) m.link = link_->result();
  if ((layout_.bilateral || task_pair_) && settled_ > 0) {
    const auto settled = static_cast<double>(settled_);
    if (judge_position_ && position_ticks_ > 0) {
      m.position_error_rms_m = std::sqrt(pos_sq_ / static_cast<double>(position_ticks_));
      m.position_error_max_m = pos_max_;
    }
    m.master_motion_p2p_m = task_pair_
                                ? std::hypot(tip_max_[0] - tip_min_[0], tip_max_[1] - tip_min_[1])
                                : xm_max_ - xm_min_;
    m.contact_fraction = static_cast<double>(contact_) / settled;
    m.peak_contact_force_N = peak_force_;
    if (contact_ > 0) {
      const auto c = static_cast<double>(contact_);
      if (judge_force_ && force_ticks_ > 0) {
        m.force_error_rms_N = std::sqrt(force_sq_ / static_cast<double>(force_ticks_));
      }
      m.rfob_error_rms_N = std::sqrt(rfob_sq_ / c);
    }
  }
  for (const FunctionState& f : functions_) {
    FunctionMetrics fm{f.config.name, f.config.kind, std::nullopt, std::nullopt, std::nullopt};
    if (f.count > 0) {
      fm.error_rms = std::sqrt(f.sq / static_cast<double>(f.count));
      fm.error_max = f.max;
      if (f.config.maps.empty()) {
        fm.control_rms = std::sqrt(f.control_sq / static_cast<double>(f.count));
      }
    }
    m.functions.push_back(std::move(fm));
  }
  if (layout_.phase_names.empty()) return m;  // no phases: nothing to say
  m.phases = spans_;
  if (!m.phases.empty()) m.phases.back().end_s = last_t_ + period_s_;
  return m;
}

namespace {

nlohmann::json opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// Each mechanism's workspace rectangle and wall face (the plot draws them).
nlohmann::json mechanisms_json(const Scenario& s) {
  nlohmann::json out = nlohmann::json::object();
  for (const scenario::MechanismSpec& m : scenario::mechanisms_of(s)) {
    nlohmann::json entry = {{"workspace_m", nullptr}, {"wall", nullptr}};
    if (m.workspace) {
      const scenario::WorkspaceSpec& w = *m.workspace;
      entry["workspace_m"] = {w.x_min_m, w.x_max_m, w.y_min_m, w.y_max_m};
    }
    if (const auto wall = scenario::tip_loads(m).wall) {
      entry["wall"] = {{"point_m", {wall->point.x_m, wall->point.y_m}},
                       {"normal", {wall->normal_x, wall->normal_y}}};
    }
    out[m.name] = std::move(entry);
  }
  return out;
}

nlohmann::json ratio(const std::optional<double>& num, const std::optional<double>& den) {
  if (!num || !den || *den <= 0.0) return nullptr;
  return *num / *den;
}

}  // namespace

nlohmann::json make_summary(const Scenario& s, const std::string& mode, const Metrics& m,
                            double wall_time_s, const nlohmann::json& extra) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["mode"] = mode;
  j["duration_s"] = static_cast<double>(m.ticks) * s.period_s;
  j["period_s"] = s.period_s;
  j["inner_period_s"] = s.inner_period();  // the nodes' and the plant's step
  j["ticks"] = m.ticks;
  j["position_error_rms_m"] = opt(m.position_error_rms_m);
  j["position_error_max_m"] = opt(m.position_error_max_m);
  j["master_motion_p2p_m"] = opt(m.master_motion_p2p_m);
  j["force_error_rms_N"] = opt(m.force_error_rms_N);
  j["peak_contact_force_N"] = opt(m.peak_contact_force_N);
  j["contact_fraction"] = opt(m.contact_fraction);
  j["rfob_error_rms_N"] = opt(m.rfob_error_rms_N);
  j["finite"] = m.finite;
  j["singular_ticks"] = m.singular_ticks;
  j["wall_time_s"] = wall_time_s;
  j["position_error_ratio"] = ratio(m.position_error_rms_m, m.master_motion_p2p_m);
  j["force_error_ratio"] = ratio(m.force_error_rms_N, m.peak_contact_force_N);
  j["rfob_error_ratio"] = ratio(m.rfob_error_rms_N, m.peak_contact_force_N);
  j["ticks_per_second"] = wall_time_s > 0.0 ? static_cast<double>(m.ticks) / wall_time_s : 0.0;
  j["scenario_hash"] = s.content_hash;
  j["delay_compensation"] =
      s.delay_compensation == scenario::DelayCompensation::tdpa ? "tdpa" : "none";
  if (s.link) {
    nlohmann::json link = m.link.is_null() ? nlohmann::json::object() : m.link;
    const auto direction = [](const scenario::LinkDirectionSpec& d) {
      return nlohmann::json{{"delay_s", d.delay_s}, {"jitter_s", d.jitter_s}, {"loss", d.loss}};
    };
    link["seed"] = s.link->seed;
    link["states"] = direction(s.link->states);
    link["commands"] = direction(s.link->commands);
    j["link"] = std::move(link);
  }
  // Each manipulator's joint: its trace columns are in m and N (prismatic)
  // or rad and N·m (revolute).
  nlohmann::json joints = nlohmann::json::object();
  for (const scenario::ManipulatorSpec& man : s.manipulators) {
    joints[man.id] = man.joint == scenario::Joint::revolute ? "revolute" : "prismatic";
  }
  j["joints"] = std::move(joints);
  j["observer_space"] =
      s.observer_space == scenario::ObserverSpace::function ? "function" : "robot";
  if (s.plant.engine == scenario::PlantEngine::mujoco) j["mechanisms"] = mechanisms_json(s);
  nlohmann::json functions = nlohmann::json::object();
  for (const FunctionMetrics& f : m.functions) {
    const std::optional<std::size_t> j_f = s.find_function(f.name);
    const bool revolute = j_f && *j_f < s.function_maps.size()
                              ? in_joint_units(s, s.functions[*j_f], s.function_maps[*j_f])
                              : j_f && in_joint_units(s, s.functions[*j_f], {});
    functions[f.name] = {{"kind", control::kind_name(f.kind)},
                         {"unit", error_unit(f.kind, revolute)},
                         {"error_rms", opt(f.error_rms)},
                         {"error_max", opt(f.error_max)},
                         {"control_rms_A", opt(f.control_rms)}};
  }
  j["functions"] = std::move(functions);
  if (!s.phases.empty()) {
    nlohmann::json phases = nlohmann::json::object();
    for (const scenario::PhaseSpec& ph : s.phases) {
      phases[ph.name] = {{"start_s", nullptr}, {"end_s", nullptr}, {"functions", ph.functions}};
    }
    // A phase that came into force more than once keeps its first span.
    for (const PhaseSpan& span : m.phases) {
      if (span.phase >= s.phases.size()) continue;
      nlohmann::json& entry = phases[s.phases[span.phase].name];
      if (!entry["start_s"].is_null()) continue;
      entry["start_s"] = span.start_s;
      entry["end_s"] = span.end_s;
    }
    j["phases"] = std::move(phases);
  }
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  return j;
}

namespace {

std::string phase_reason(const scenario::PhaseSpec& ph, std::size_t index) {
  if (index == 0) return "first phase";
  if (ph.when) {
    const bool above = ph.when->above.has_value();
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", above ? *ph.when->above : ph.when->below.value_or(0.0));
    return "when " + ph.when->signal + (above ? " above " : " below ") + buf;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", ph.at_s.value_or(0.0));
  return std::string("at_s ") + buf;
}

}  // namespace

std::string phase_events(const Scenario& s, const Metrics& m,
                         const std::vector<AppliedRequest>& requests) {
  std::string out;
  std::optional<std::size_t> from;
  std::size_t next_request = 0;
  const auto requests_until = [&](std::uint64_t tick) {
    for (; next_request < requests.size() && requests[next_request].tick <= tick; ++next_request) {
      const AppliedRequest& r = requests[next_request];
      out += nlohmann::json({{"tick", r.tick},
                             {"t_s", static_cast<double>(r.tick) * s.period_s},
                             {"event", "request"},
                             {"request", r.text}})
                 .dump() +
             '\n';
    }
  };
  for (const PhaseSpan& span : m.phases) {
    if (span.phase >= s.phases.size()) continue;
    requests_until(span.start_tick);
    // A switch on the tick of an operator's phase or clutch request is its doing.
    std::string requested;
    for (const AppliedRequest& r : requests) {
      if (r.tick == span.start_tick &&
          (r.text.rfind("phase ", 0) == 0 || r.text.rfind("clutch ", 0) == 0)) {
        requested = "request " + r.text;
      }
    }
    nlohmann::json line = {
        {"tick", span.start_tick},
        {"t_s", span.start_s},
        {"event", "phase"},
        {"phase", s.phases[span.phase].name},
        {"from", from ? nlohmann::json(s.phases[*from].name) : nullptr},
        {"reason", requested.empty() ? phase_reason(s.phases[span.phase], span.phase) : requested}};
    out += line.dump() + '\n';
    from = span.phase;
  }
  requests_until(UINT64_MAX);
  return out;
}

std::vector<AppliedRequest> read_request_events(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<AppliedRequest> out;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fail = [&](const std::string& why) {
      return std::runtime_error(path.string() + ":" + std::to_string(line) + ": " + why);
    };
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw fail(std::string("not a JSON line (") + e.what() + ")");
    }
    if (!j.is_object() || !j.contains("event") || !j["event"].is_string()) {
      throw fail("expected an object with an \"event\"");
    }
    if (j["event"] != "request") continue;
    if (!j.contains("tick") || !j["tick"].is_number_unsigned() || !j.contains("request") ||
        !j["request"].is_string()) {
      throw fail("a request event needs \"tick\" (an unsigned integer) and \"request\" (text)");
    }
    out.push_back({j["tick"].get<std::uint64_t>(), j["request"].get<std::string>()});
  }
  return out;
}

void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value) {
  write_text_atomic(path, value.dump(2) + '\n');
}

void write_text_atomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot create " + tmp.string());
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + ": " + ec.message());
}

}  // namespace teleop::record
