#include "teleop/control/coordinator.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::control {
namespace {

void require(bool ok, const FunctionConfig& f, const char* what) {
  if (!ok) {
    throw std::invalid_argument("function '" + f.name + "': " + what);
  }
}

bool all_finite(const Vec& v) noexcept { return v.allFinite(); }

// A function's maps and controller gains (throws std::invalid_argument naming it).
void check_function(const FunctionConfig& f, std::size_t n_manipulators) {
  for (const MapTerm& m : f.maps) {
    require(m.map != nullptr && m.joints.size() == m.map->joints(), f,
            "a map needs one joint per coordinate");
    for (std::size_t q : m.joints) require(q < n_manipulators, f, "a map's joint is out of range");
    require(std::isfinite(m.coefficient) && std::isfinite(m.min_manipulability) &&
                m.min_manipulability >= 0.0,
            f, "a map's coefficient and min_manipulability must be finite (and >= 0)");
  }
  require(std::isfinite(f.dob_cutoff_rad_s) && f.dob_cutoff_rad_s >= 0.0, f,
          "dob_cutoff_rad_s must be finite and >= 0");
  require(f.maps.empty() || f.kind != FunctionKind::impedance, f,
          "an impedance function cannot have maps");
  const ControllerConfig& c = f.controller;
  require(std::isfinite(c.limit) && c.limit > 0.0, f, "controller limit must be > 0");
  if (f.kind == FunctionKind::impedance) {
    require(c.type == ControllerType::impedance, f,
            "an impedance function needs an impedance controller");
    require(std::isfinite(c.virtual_mass_kg) && c.virtual_mass_kg > 0.0, f,
            "virtual_mass_kg must be > 0");
    require(std::isfinite(c.virtual_damping_Ns_per_m) && c.virtual_damping_Ns_per_m >= 0.0, f,
            "virtual_damping_Ns_per_m must be >= 0");
    require(std::isfinite(c.virtual_stiffness_N_per_m) && c.virtual_stiffness_N_per_m >= 0.0, f,
            "virtual_stiffness_N_per_m must be >= 0");
    require(std::isfinite(c.rest), f, "rest must be finite");
    return;
  }
  if (f.kind == FunctionKind::force) {
    require(c.type == ControllerType::force || c.type == ControllerType::force_pd, f,
            "a force function needs a force or force_pd controller");
    require(std::isfinite(c.Kf) && c.Kf > 0.0, f, "Kf must be > 0");
    if (c.type == ControllerType::force_pd) {
      require(std::isfinite(c.Kd) && c.Kd >= 0.0, f, "force_pd needs Kd >= 0");
      require(std::isfinite(c.derivative_cutoff_rad_s) && c.derivative_cutoff_rad_s > 0.0, f,
              "force_pd needs derivative_cutoff_rad_s > 0");
    }
    return;
  }
  switch (c.type) {
    case ControllerType::smc:
      require(std::isfinite(c.C) && c.C > 0.0 && std::isfinite(c.D) && c.D > 0.0, f,
              "smc needs C > 0 and D > 0");
      break;
    case ControllerType::smc_discrete:
      require(std::isfinite(c.C) && c.C > 0.0 && std::isfinite(c.D) && c.D > 0.0, f,
              "smc_discrete needs C > 0 and D > 0");
      require(std::isfinite(c.Ku) && c.Ku > 0.0 && c.Ku <= 1.0, f,
              "smc_discrete needs 0 < Ku <= 1");
      break;
    case ControllerType::pd:
      require(std::isfinite(c.Kp) && c.Kp >= 0.0 && std::isfinite(c.Kd) && c.Kd >= 0.0, f,
              "pd needs Kp >= 0 and Kd >= 0");
      break;
    case ControllerType::force:
    case ControllerType::force_pd:
    case ControllerType::impedance:
      require(false, f, "a position function needs an smc, pd or smc_discrete controller");
  }
}

}  // namespace

FunctionCoordinator::FunctionCoordinator(std::vector<FunctionConfig> functions,
                                         std::size_t n_manipulators, double period_s,
                                         int master_index, int slave_index,
                                         std::vector<PhaseConfig> phases)
    : functions_(std::move(functions)),
      configs_(std::move(phases)),
      period_s_(period_s),
      master_(master_index),
      slave_(slave_index) {
  implicit_phase_ = configs_.empty();
  if (implicit_phase_) {
    PhaseConfig all;
    all.name = "all";
    for (std::size_t j = 0; j < functions_.size(); ++j) all.functions.push_back(j);
    all.ramp_s = 0.0;
    configs_.push_back(std::move(all));
  }
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("coordinator: period_s must be positive");
  }
  const int n = static_cast<int>(n_manipulators);
  if (master_ >= n || slave_ >= n) {
    throw std::invalid_argument("coordinator: bilateral index out of range");
  }
  for (const auto& f : functions_) check_function(f, n_manipulators);
  build_phases(n_manipulators);
  for (std::size_t j = 0; j < functions_.size(); ++j) {
    const double g = functions_[j].dob_cutoff_rad_s;
    dob_alpha_[j] = g > 0.0 ? filter_alpha(g, period_s_) : 0.0;
    observing_ = observing_ || g > 0.0;
  }
  reset();
}

void FunctionCoordinator::build_phases(std::size_t n) {
  if (functions_.size() > static_cast<std::size_t>(kMaxManipulators)) {
    if (implicit_phase_) (void)build_function_space(functions_, n);  // says why
    throw FunctionSpaceError("at most " + std::to_string(kMaxManipulators) + " functions, got " +
                             std::to_string(functions_.size()));
  }
  if (configs_.size() > 255) throw std::invalid_argument("coordinator: at most 255 phases");
  const int f = static_cast<int>(functions_.size());
  rows_ = Mat::Zero(f, static_cast<int>(n));
  for (int j = 0; j < f; ++j) {
    const auto& c = functions_[static_cast<std::size_t>(j)].coefficients;
    for (std::size_t i = 0; i < c.size() && i < n; ++i) rows_(j, static_cast<int>(i)) = c[i];
  }
  for (const PhaseConfig& config : configs_) {
    std::vector<FunctionConfig> set;
    Phase p;
    for (std::size_t r = 0; r < config.functions.size(); ++r) {
      const std::size_t j = config.functions[r];
      if (j >= functions_.size() || r >= static_cast<std::size_t>(kMaxManipulators)) {
        throw FunctionSpaceError("phase '" + config.name + "': no function " + std::to_string(j));
      }
      set.push_back(functions_[j]);
      p.rows[r] = static_cast<int>(j);
      p.has[j] = true;
    }
    for (const FunctionConfig& fc : set) p.nonlinear = p.nonlinear || !fc.maps.empty();
    try {
      if (p.nonlinear) {
        // J(q) is known at run time only: its rank is checked every tick.
        if (set.size() != n) (void)build_function_space(set, n);  // says why
        p.space.T = Mat::Zero(static_cast<int>(n), static_cast<int>(n));
        for (std::size_t r = 0; r < n; ++r)
          p.space.T.row(static_cast<int>(r)) = rows_.row(p.rows[r]);
        p.space.T_inv = Mat::Zero(static_cast<int>(n), static_cast<int>(n));
      } else {
        p.space = build_function_space(set, n);
      }
    } catch (const FunctionSpaceError& e) {
      if (implicit_phase_) throw;
      throw FunctionSpaceError("phase '" + config.name + "': " + e.what());
    }
    if (!(std::isfinite(config.ramp_s) && config.ramp_s >= 0.0)) {
      throw std::invalid_argument("phase '" + config.name + "': ramp_s must be >= 0");
    }
    p.ramp_ticks = static_cast<int>(std::lround(config.ramp_s / period_s_));
    phases_.push_back(std::move(p));
  }
  a_prev_ = Vec::Zero(static_cast<int>(n));
  a_old_ = Vec::Zero(static_cast<int>(n));
  v_cmd_ = Vec::Zero(f);
  v_row_ = Vec::Zero(static_cast<int>(n));
  augmented_ = Mat::Zero(static_cast<int>(n), 2 * static_cast<int>(n));
  jac_ = rows_;
  jdq_ = Vec::Zero(f);
  j_phase_ = Mat::Zero(static_cast<int>(n), static_cast<int>(n));
  j_inv_ = j_phase_;
}

void FunctionCoordinator::reset() noexcept {
  memory_ = {};
  dob_z_ = {};
  dhat_prev_ = {};
  restart_dob_ = true;
  ref_offset_ = {};
  offset_pending_ = {};
  phase_ = previous_ = 0;
  blend_tick_ = phases_.empty() ? 0 : phases_[0].ramp_ticks;
  a_prev_.setZero();
  scheduled_count_ = retune_count_ = 0;
  manual_ = clutched_ = false;
}

void FunctionCoordinator::begin_reengage(double rate_m_per_s) noexcept {
  memory_ = {};
  dob_z_ = {};  // restarted below from the functions' rates (d̂ = 0)
  dhat_prev_ = {};
  restart_dob_ = true;
  offset_pending_.fill(true);
  offset_rate_.fill(std::abs(rate_m_per_s));
  offset_tail_.fill(true);
  blend_tick_ = phases_[phase_].ramp_ticks;  // no blend from a phase left during HOLD
}

void FunctionCoordinator::begin_phase(std::size_t next, bool keep_offset) noexcept {
  const Phase& from = phases_[phase_];
  const Phase& to = phases_[next];
  for (int r = 0; r < rows_.cols(); ++r) {
    const int j = to.rows[static_cast<std::size_t>(r)];
    const auto ju = static_cast<std::size_t>(j);
    if (from.has[ju]) continue;
    // Bumpless: a position function coming into force starts from where
    // it is; a discrete SMC from the acceleration its row got last tick.
    if (functions_[ju].kind == FunctionKind::position) {
      offset_pending_[ju] = true;
      offset_rate_[ju] = keep_offset ? 0.0 : switch_rate_;
      offset_tail_[ju] = false;
    }
    // The row's own share of last tick's command: without its DOB's d̂.
    const double v_prev = jac_.row(j).dot(a_prev_) - dhat_prev_[ju];
    memory_[ju] = RowMemory{.v_prev = functions_[ju].maps.empty() ? v_prev : v_prev + jdq_(j)};
  }
  previous_ = phase_;
  phase_ = next;
  blend_tick_ = 0;
}

bool FunctionCoordinator::schedule(const OperatorRequest& request, std::uint64_t tick) noexcept {
  if (scheduled_count_ >= scheduled_.size()) return false;
  scheduled_[scheduled_count_++] = {request, tick};
  return true;
}

bool FunctionCoordinator::apply_requests(std::uint64_t tick) noexcept {
  advance_retunes();
  const std::size_t before = phase_;
  std::size_t kept = 0;
  for (std::size_t k = 0; k < scheduled_count_; ++k) {
    if (scheduled_[k].tick <= tick) {
      apply(scheduled_[k].request);
    } else {
      scheduled_[kept++] = scheduled_[k];  // in the order they were scheduled
    }
  }
  scheduled_count_ = kept;
  return phase_ != before;
}

double* FunctionCoordinator::tunable(std::size_t function, double ControllerConfig::*key) noexcept {
  FunctionConfig& f = functions_[function];
  return key == nullptr ? &f.reference.value : &(f.controller.*key);
}

void FunctionCoordinator::apply(const OperatorRequest& r) noexcept {
  switch (r.kind) {
    case OperatorRequest::Kind::phase:
      manual_ = true;
      clutched_ = false;
      if (r.phase != phase_) begin_phase(r.phase, configs_[r.phase].keep_offset);
      break;
    case OperatorRequest::Kind::clutch_on:
      if (clutched_ || r.phase == phase_) break;
      manual_ = true;
      clutched_ = true;
      clutched_from_ = phase_;
      begin_phase(r.phase, true);
      break;
    case OperatorRequest::Kind::clutch_off:
      if (!clutched_) break;
      clutched_ = false;
      begin_phase(clutched_from_, true);
      break;
    case OperatorRequest::Kind::coefficient: set_coefficient(r.function, r.column, r.value); break;
    case OperatorRequest::Kind::set: {
      double* value = tunable(r.function, r.key);
      const int ticks = std::max(1, phases_[phase_].ramp_ticks);
      // One retune per value: a new one replaces one under way.
      std::size_t slot = 0;
      while (slot < retune_count_ &&
             !(retunes_[slot].function == r.function && retunes_[slot].key == r.key)) {
        ++slot;
      }
      // The first step of the ramp takes effect on this tick.
      const double step = (r.value - *value) / ticks;
      *value = ticks == 1 ? r.value : *value + step;
      if (slot == retune_count_) {
        if (ticks == 1) break;
        if (retune_count_ == retunes_.size()) {
          *value = r.value;  // no room to ramp: at once
          break;
        }
        ++retune_count_;
      }
      retunes_[slot] = {r.function, r.key, step, r.value, ticks - 1};
      break;
    }
  }
}

namespace {

// T⁻¹ by Gauss-Jordan elimination with partial pivoting on [T | I], in the
// preallocated `aug` (n × 2n): no allocation. False (T_inv untouched) when
// a pivot vanishes.
bool invert_in_place(const Mat& t, Mat& t_inv, Mat& aug) noexcept {
  const Eigen::Index n = t.rows();
  const double scale = t.cwiseAbs().maxCoeff();  // the pivot test is relative to T's size
  aug.leftCols(n) = t;
  aug.rightCols(n).setIdentity();
  for (Eigen::Index c = 0; c < n; ++c) {
    Eigen::Index pivot = c;
    for (Eigen::Index r = c + 1; r < n; ++r) {
      if (std::abs(aug(r, c)) > std::abs(aug(pivot, c))) pivot = r;
    }
    if (!(std::abs(aug(pivot, c)) > 1e-12 * scale)) return false;
    if (pivot != c) aug.row(pivot).swap(aug.row(c));
    aug.row(c) /= aug(c, c);
    for (Eigen::Index r = 0; r < n; ++r) {
      if (r != c) aug.row(r) -= aug(r, c) * aug.row(c);
    }
  }
  t_inv = aug.rightCols(n);
  return true;
}

}  // namespace

bool FunctionCoordinator::rebuild_phases(std::size_t function, std::size_t column,
                                         double value) noexcept {
  const int j = static_cast<int>(function), i = static_cast<int>(column);
  rows_(j, i) = value;
  if (functions_[function].maps.empty()) jac_(j, i) = value;
  bool ok = true;
  for (Phase& p : phases_) {
    if (!p.has[function]) continue;
    for (int r = 0; r < rows_.cols(); ++r) {
      if (p.rows[static_cast<std::size_t>(r)] == j) p.space.T(r, i) = value;
    }
    ok = invert_in_place(p.space.T, p.space.T_inv, augmented_) && ok;
  }
  return ok;
}

void FunctionCoordinator::set_coefficient(std::size_t function, std::size_t column,
                                          double value) noexcept {
  const double before = rows_(static_cast<int>(function), static_cast<int>(column));
  if (!rebuild_phases(function, column, value)) {
    // parse_request checked the rank; should a pivot vanish all the same,
    // every phase goes back to the old row (whose T was invertible).
    (void)rebuild_phases(function, column, before);
    return;
  }
  if (functions_[function].kind == FunctionKind::position) {
    offset_pending_[function] = true;
    offset_rate_[function] = switch_rate_;
    offset_tail_[function] = false;
  }
}

void FunctionCoordinator::advance_retunes() noexcept {
  std::size_t kept = 0;
  for (std::size_t k = 0; k < retune_count_; ++k) {
    Retune& t = retunes_[k];
    if (t.ticks_left <= 0) continue;
    double* value = tunable(t.function, t.key);
    *value = --t.ticks_left == 0 ? t.target : *value + t.step;
    if (t.ticks_left > 0) retunes_[kept++] = t;
  }
  retune_count_ = kept;
}

bool FunctionCoordinator::triggered(const PhaseTrigger& trigger, double t_s, const Vec& x,
                                    const Vec& fhat, const Vec& eps) const noexcept {
  double signal = 0.0;
  switch (trigger.source) {
    case PhaseTrigger::Source::time: return t_s + 0.5 * period_s_ >= trigger.value;
    case PhaseTrigger::Source::fhat: signal = fhat(static_cast<int>(trigger.index)); break;
    case PhaseTrigger::Source::x: signal = x(static_cast<int>(trigger.index)); break;
    case PhaseTrigger::Source::eps: signal = eps(static_cast<int>(trigger.index)); break;
  }
  return trigger.above ? signal > trigger.value : signal < trigger.value;
}

CoordinatorOutput FunctionCoordinator::make_output() const {
  const int f = static_cast<int>(size());
  CoordinatorOutput out;
  out.a = Vec::Zero(static_cast<int>(manipulators()));
  out.eps = Vec::Zero(f);
  out.eps_rate = Vec::Zero(f);
  out.v = Vec::Zero(f);
  out.sigma = Vec::Zero(f);
  out.dhat = Vec::Zero(f);
  return out;
}

bool FunctionCoordinator::values(const Vec& x, const Vec& v, const Vec& fhat,
                                 CoordinatorOutput& out) noexcept {
  bool defined = true;
  for (int j = 0; j < rows_.rows(); ++j) {
    const bool force = functions_[static_cast<std::size_t>(j)].kind == FunctionKind::force;
    out.eps_rate(j) = rows_.row(j).dot(v);
    out.eps(j) = force ? rows_.row(j).dot(fhat) : rows_.row(j).dot(x);
    if (!functions_[static_cast<std::size_t>(j)].maps.empty()) {
      defined = map_row(j, x, v, fhat, out) && defined;
    }
  }
  return defined;
}

bool FunctionCoordinator::map_row(int j, const Vec& x, const Vec& v, const Vec& fhat,
                                  CoordinatorOutput& out) noexcept {
  const FunctionConfig& f = functions_[static_cast<std::size_t>(j)];
  const bool force = f.kind == FunctionKind::force;
  jac_.row(j) = rows_.row(j);
  jdq_(j) = 0.0;
  std::array<double, MapEval::kMaxJoints> q{}, qd{}, tau{};
  for (const MapTerm& m : f.maps) {
    const std::size_t k = m.joints.size();
    for (std::size_t i = 0; i < k; ++i) {
      const int col = static_cast<int>(m.joints[i]);
      q[i] = x(col);
      qd[i] = v(col);
      tau[i] = fhat(col);
    }
    const std::span<const double> qs(q.data(), k), qds(qd.data(), k), taus(tau.data(), k);
    MapEval e;
    double w = 0.0, f_task = 0.0;
    if (!m.map->evaluate(qs, qds, e) || (force && !m.map->task_force(qs, taus, f_task))) {
      return false;
    }
    // A map without a manipulability measure passes only an unset bound.
    if (!m.map->manipulability(qs, w) ? m.min_manipulability > 0.0 : w < m.min_manipulability) {
      return false;
    }
    for (std::size_t i = 0; i < k; ++i) {
      jac_(j, static_cast<int>(m.joints[i])) += m.coefficient * e.jacobian[i];
    }
    jdq_(j) += m.coefficient * e.jdot_qdot;
    out.eps(j) += m.coefficient * (force ? f_task : e.value);
  }
  out.eps_rate(j) = jac_.row(j).dot(v);
  return true;
}

bool FunctionCoordinator::step(double t_s, const Vec& x, const Vec& v, const Vec& fhat,
                               CoordinatorOutput& out) noexcept {
  const int n = static_cast<int>(manipulators());
  const int f = static_cast<int>(size());
  out.a.setZero(n);
  out.eps.setZero(f);
  out.eps_rate.setZero(f);
  out.v.setZero(f);
  out.sigma.setZero(f);
  out.dhat.setZero(f);
  out.eps_x = 0.0;
  out.eps_f = 0.0;
  out.force_limited = false;
  out.reengaging = false;
  out.switched = false;
  out.singular = false;
  if (x.size() != n || v.size() != n || fhat.size() != n || !all_finite(x) || !all_finite(v) ||
      !all_finite(fhat)) {
    out.phase = static_cast<std::uint8_t>(phase_);
    return false;
  }
  if (master_ >= 0 && slave_ >= 0) {
    out.eps_x = x(master_) - x(slave_);
    out.eps_f = fhat(master_) + fhat(slave_);
  }
  // The operator's requests of this tick first (a changed row is valued
  // with its new coefficients); then every phase whose trigger holds
  // begins, in order: one per tick, or several when a coordinator
  // (re)starts in the middle of a run (its timed phases are caught up on
  // its first tick).
  if (apply_requests(static_cast<std::uint64_t>(std::llround(t_s / period_s_)))) {
    out.switched = true;
  }
  const bool defined = values(x, v, fhat, out);
  while (!manual_ && phase_ + 1 < phases_.size() &&
         triggered(configs_[phase_ + 1].start, t_s, x, fhat, out.eps)) {
    begin_phase(phase_ + 1, configs_[phase_ + 1].keep_offset);
    out.switched = true;
  }
  out.phase = static_cast<std::uint8_t>(phase_);

  if (observing_ && defined) observe_functions(out);

  const Phase& now = phases_[phase_];
  const bool blending = blend_tick_ < now.ramp_ticks;
  const Phase& before = phases_[previous_];
  for (int j = 0; j < f; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    if (now.has[ju] || (blending && before.has[ju])) out.v(j) = control(j, t_s, fhat, out);
  }
  for (auto& pending : offset_pending_) pending = false;
  v_cmd_ = out.v + out.dhat;
  bool regular = defined && accelerations(now, v_cmd_, out.a);
  if (blending) {
    // From the previous set's accelerations to the new set's, linearly.
    ++blend_tick_;
    const double w = static_cast<double>(blend_tick_) / static_cast<double>(now.ramp_ticks);
    regular = accelerations(before, v_cmd_, a_old_) && regular;
    out.a = (1.0 - w) * a_old_ + w * out.a;
  }
  if (!regular || !all_finite(out.a)) {
    // Singular: no acceleration and a HOLD, never a NaN.
    out.singular = true;
    out.a.setZero();
  }
  out.workspace_limited.fill(false);
  if (!out.singular) limit_tips(x, v, out);
  a_prev_ = out.a;
  return !out.singular;
}

void FunctionCoordinator::observe_functions(CoordinatorOutput& out) noexcept {
  for (int j = 0; j < out.eps.size(); ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const double alpha = dob_alpha_[ju];
    if (alpha == 0.0) continue;
    const FunctionConfig& fn = functions_[ju];
    const double g = fn.dob_cutoff_rad_s;
    const double rate = out.eps_rate(j);
    double& z = dob_z_[ju];
    if (restart_dob_) z = g * rate;  // d̂ = 0 from here, the filter at rest
    // What the row was commanded: J_j a_{k−1} (+ J̇_j q̇ for a nonlinear row).
    const double u = jac_.row(j).dot(a_prev_) + (fn.maps.empty() ? 0.0 : jdq_(j));
    z += alpha * (u + g * rate - z);
    const double limit = fn.controller.limit;
    out.dhat(j) = std::clamp(z - g * rate, -limit, limit);
    dhat_prev_[ju] = out.dhat(j);
  }
  restart_dob_ = false;
}

void FunctionCoordinator::set_tip_workspaces(std::vector<TipWorkspace> workspaces) {
  tip_limits_.clear();
  const std::size_t n = manipulators();
  for (std::size_t k = 0; k < workspaces.size(); ++k) {
    const TipWorkspace& w = workspaces[k];
    const std::string at = "tip workspace " + std::to_string(k) + ": ";
    if (w.theta1 >= n || w.theta5 >= n || w.theta1 == w.theta5) {
      throw std::invalid_argument(at + "theta1, theta5 must be two manipulators < " +
                                  std::to_string(n));
    }
    if (!(w.x_min_m < w.x_max_m && w.y_min_m < w.y_max_m)) {
      throw std::invalid_argument(at + "expected x_min_m < x_max_m and y_min_m < y_max_m");
    }
    if (!(std::isfinite(w.stiffness_per_s2) && w.stiffness_per_s2 > 0.0 &&
          std::isfinite(w.damping_per_s) && w.damping_per_s > 0.0)) {
      throw std::invalid_argument(at + "the wall's stiffness and damping must be finite and > 0");
    }
    tip_limits_.push_back(
        {w, PantographTipMap(w.geometry, TipAxis::x), PantographTipMap(w.geometry, TipAxis::y)});
  }
}

namespace {

// A one-sided wall on one axis: the acceleration along it, limited to no
// more outward than the wall's push (true where the wall is crossed).
bool wall_axis(double p, double pdot, double lo, double hi, double k, double b,
               double& accel) noexcept {
  if (p > hi) {
    accel = std::min(accel, -k * (p - hi) - b * pdot);
    return true;
  }
  if (p < lo) {
    accel = std::max(accel, -k * (p - lo) - b * pdot);
    return true;
  }
  return false;
}

}  // namespace

void FunctionCoordinator::limit_tips(const Vec& x, const Vec& v,
                                     CoordinatorOutput& out) const noexcept {
  for (const TipLimit& l : tip_limits_) {
    const TipWorkspace& w = l.w;
    const int i1 = static_cast<int>(w.theta1), i5 = static_cast<int>(w.theta5);
    const double q[2] = {x(i1), x(i5)};
    const double qd[2] = {v(i1), v(i5)};
    MapEval ex, ey;
    if (!l.x_map.evaluate(q, qd, ex) || !l.y_map.evaluate(q, qd, ey)) continue;
    Eigen::Matrix2d j;
    j << ex.jacobian[0], ex.jacobian[1], ey.jacobian[0], ey.jacobian[1];
    const Eigen::Vector2d jdq(ex.jdot_qdot, ey.jdot_qdot);
    const Eigen::Vector2d pdot = j * Eigen::Vector2d(qd[0], qd[1]);
    Eigen::Vector2d pddot = j * Eigen::Vector2d(out.a(i1), out.a(i5)) + jdq;
    const bool hit_x = wall_axis(ex.value, pdot.x(), w.x_min_m, w.x_max_m, w.stiffness_per_s2,
                                 w.damping_per_s, pddot.x());
    const bool hit_y = wall_axis(ey.value, pdot.y(), w.y_min_m, w.y_max_m, w.stiffness_per_s2,
                                 w.damping_per_s, pddot.y());
    if (!hit_x && !hit_y) continue;
    const double det = j.determinant();
    if (!(std::abs(det) > 0.0)) continue;
    const Eigen::Vector2d a = j.inverse() * (pddot - jdq);
    out.a(i1) = a.x();
    out.a(i5) = a.y();
    out.workspace_limited[w.theta1] = out.workspace_limited[w.theta5] = true;
  }
}

FunctionCoordinator::OwnGains FunctionCoordinator::own_gains(
    std::size_t i, const CoordinatorOutput& out) const noexcept {
  OwnGains g;
  const Phase& p = phases_[phase_];
  const int n = static_cast<int>(manipulators());
  const int ii = static_cast<int>(i);
  for (int r = 0; r < n; ++r) {
    const int j = p.rows[static_cast<std::size_t>(r)];
    const FunctionConfig& fn = functions_[static_cast<std::size_t>(j)];
    const ControllerConfig& c = fn.controller;
    if (!fn.maps.empty() || std::abs(out.v(j)) >= c.limit) continue;
    double s_eps = 0.0, s_rate = 0.0, s_force = 0.0;
    switch (c.type) {
      case ControllerType::smc:
        s_eps = -c.D * c.C;
        s_rate = -(c.C + c.D);
        break;
      case ControllerType::pd:
        s_eps = -c.Kp;
        s_rate = -c.Kd;
        break;
      case ControllerType::force: s_force = out.force_limited ? 0.0 : c.Kf; break;
      case ControllerType::impedance:
        s_eps = -c.virtual_stiffness_N_per_m / c.virtual_mass_kg;
        s_rate = -c.virtual_damping_Ns_per_m / c.virtual_mass_kg;
        s_force = 1.0 / c.virtual_mass_kg;
        break;
      case ControllerType::smc_discrete:
      case ControllerType::force_pd: break;
    }
    const double w = p.space.T_inv(ii, r) * rows_(j, ii);
    g.x += w * s_eps;
    g.v += w * s_rate;
    g.f += w * s_force;
  }
  return g;
}

bool FunctionCoordinator::accelerations(const Phase& p, const Vec& v, Vec& a) noexcept {
  const int n = static_cast<int>(manipulators());
  if (!p.nonlinear) {
    for (int r = 0; r < n; ++r) v_row_(r) = v(p.rows[static_cast<std::size_t>(r)]);
    a.noalias() = p.space.T_inv * v_row_;
    return true;
  }
  // ε̈ = J q̈ + J̇ q̇ = v  ⇒  q̈ = J⁻¹ (v − J̇ q̇).
  for (int r = 0; r < n; ++r) {
    const int j = p.rows[static_cast<std::size_t>(r)];
    j_phase_.row(r) = jac_.row(j);
    v_row_(r) = v(j) - jdq_(j);
  }
  if (!invert_in_place(j_phase_, j_inv_, augmented_)) return false;
  a.noalias() = j_inv_ * v_row_;
  return true;
}

double FunctionCoordinator::control(int j, double t_s, const Vec& fhat,
                                    CoordinatorOutput& out) noexcept {
  const FunctionConfig& f = functions_[static_cast<std::size_t>(j)];
  SignalSample& last = last_ref_[static_cast<std::size_t>(j)];
  const std::optional<SignalSample> sample = reference_at(f, t_s);
  last = sample ? *sample : SignalSample{last.value, 0.0, 0.0};
  const SignalSample ref = last;
  double vj = 0.0;
  switch (f.kind) {
    case FunctionKind::force: vj = force_row(j, ref, out); break;
    case FunctionKind::position: vj = position_row(j, ref, out); break;
    case FunctionKind::impedance: vj = impedance_row(j, fhat, out); break;
  }
  return std::clamp(vj, -f.controller.limit, f.controller.limit);
}

double FunctionCoordinator::force_row(int j, const SignalSample& ref,
                                      CoordinatorOutput& out) noexcept {
  const ControllerConfig& c = functions_[static_cast<std::size_t>(j)].controller;
  double error = out.eps(j) - ref.value;
  if (std::abs(error) > force_limit_N_) {
    error = std::copysign(force_limit_N_, error);
    out.force_limited = true;
  }
  if (c.type != ControllerType::force_pd) return c.Kf * error;
  // The error's rate through g_d s / (s + g_d), backward Euler; no rate on
  // a row's first tick in force (after a reset, a HOLD or a switch).
  RowMemory& m = memory_[static_cast<std::size_t>(j)];
  const double g = c.derivative_cutoff_rad_s;
  m.error_rate =
      m.started ? (m.error_rate + g * (error - m.error_prev)) / (1.0 + g * period_s_) : 0.0;
  m.error_prev = error;
  m.started = true;
  return c.Kf * error + c.Kd * m.error_rate;
}

double FunctionCoordinator::position_row(int j, SignalSample ref, CoordinatorOutput& out) noexcept {
  const auto ju = static_cast<std::size_t>(j);
  const ControllerConfig& c = functions_[ju].controller;
  const double eps = out.eps(j);
  const double eps_rate = out.eps_rate(j);
  // Re-engagement and phase switches: the reference is offset to where the
  // function is and ramps back at a bounded rate.
  double& offset = ref_offset_[ju];
  if (offset_pending_[ju]) offset = eps - ref.value;
  if (offset != 0.0) {
    const double rate = offset_rate_[ju];
    ref.value += offset;
    if (rate > 0.0) {  // returning; a kept offset (rate 0) is the new reference
      // After a HOLD the last kReengageTailS of the return slow down as
      // |offset| / kReengageTailS, so the reference's rate reaches 0
      // without a step (no step in the acceleration as the return ends).
      const double r = offset_tail_[ju] ? std::min(rate, std::abs(offset) / kReengageTailS) : rate;
      const double step = r * period_s_;
      ref.rate -= std::copysign(r, offset);
      const bool done = std::abs(offset) <= step || (offset_tail_[ju] && std::abs(offset) < 1e-9);
      offset = done ? 0.0 : offset - std::copysign(step, offset);
      out.reengaging = true;
    }
  }
  const double e = ref.value - eps;
  const double e_rate = ref.rate - eps_rate;
  switch (c.type) {
    case ControllerType::smc: {
      const double sigma = c.C * e + e_rate;
      out.sigma(j) = sigma;
      return ref.accel + c.C * e_rate + c.D * sigma;
    }
    case ControllerType::pd: return ref.accel + c.Kp * e + c.Kd * e_rate;
    case ControllerType::smc_discrete: {
      // v_k = v_{k−1} + Ku [(σ_k − σ_{k−1})/Ts + D σ_k]: the increment moves
      // v toward the equivalent control estimated from the last change of σ
      // plus the reaching term Dσ (σ̇ + Dσ = 0).
      const double sigma = c.C * e + e_rate;
      out.sigma(j) = sigma;
      RowMemory& m = memory_[ju];
      const double dsigma = m.started ? (sigma - m.sigma_prev) / period_s_ : 0.0;
      const double vj = std::clamp(m.v_prev + c.Ku * (dsigma + c.D * sigma), -c.limit, c.limit);
      m.v_prev = vj;
      m.sigma_prev = sigma;
      m.started = true;
      return vj;
    }
    case ControllerType::force:
    case ControllerType::force_pd:
    case ControllerType::impedance: break;
  }
  return 0.0;
}

double FunctionCoordinator::impedance_row(int j, const Vec& fhat,
                                          const CoordinatorOutput& out) const noexcept {
  const ControllerConfig& c = functions_[static_cast<std::size_t>(j)].controller;
  // The force on the row: the nodes' estimates of the force on each
  // manipulator, projected on T_j (positive along +ε_j).
  const double force = rows_.row(j).dot(fhat);
  return (force - c.virtual_damping_Ns_per_m * out.eps_rate(j) -
          c.virtual_stiffness_N_per_m * (out.eps(j) - c.rest)) /
         c.virtual_mass_kg;
}

}  // namespace teleop::control
