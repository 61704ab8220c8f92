#include "teleop/control/coordinator.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::control {
namespace {

void require(bool ok, const FunctionConfig& f, const char* what) {
  if (!ok) {
    throw std::invalid_argument("function '" + f.name + "': " + what);
  }
}

bool all_finite(const Vec& v) noexcept { return v.allFinite(); }

}  // namespace

FunctionCoordinator::FunctionCoordinator(std::vector<FunctionConfig> functions,
                                         std::size_t n_manipulators, double period_s,
                                         int master_index, int slave_index)
    : functions_(std::move(functions)),
      space_(build_function_space(functions_, n_manipulators)),
      period_s_(period_s),
      master_(master_index),
      slave_(slave_index) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("coordinator: period_s must be positive");
  }
  const int n = static_cast<int>(n_manipulators);
  if (master_ >= n || slave_ >= n) {
    throw std::invalid_argument("coordinator: bilateral index out of range");
  }
  for (const auto& f : functions_) {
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
      continue;
    }
    if (f.kind == FunctionKind::force) {
      require(c.type == ControllerType::force, f, "a force function needs a force controller");
      require(std::isfinite(c.Kf) && c.Kf > 0.0, f, "Kf must be > 0");
      continue;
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
      case ControllerType::impedance:
        require(false, f, "a position function needs an smc, pd or smc_discrete controller");
    }
  }
}

void FunctionCoordinator::reset() noexcept {
  memory_ = {};
  ref_offset_ = {};
  reengage_pending_ = false;
}

void FunctionCoordinator::begin_reengage(double rate_m_per_s) noexcept {
  memory_ = {};
  reengage_pending_ = true;
  reengage_rate_ = std::abs(rate_m_per_s);
}

CoordinatorOutput FunctionCoordinator::make_output() const {
  const int n = static_cast<int>(size());
  CoordinatorOutput out;
  out.a = Vec::Zero(n);
  out.eps = Vec::Zero(n);
  out.eps_rate = Vec::Zero(n);
  out.v = Vec::Zero(n);
  out.sigma = Vec::Zero(n);
  return out;
}

bool FunctionCoordinator::step(double t_s, const Vec& x, const Vec& v, const Vec& fhat,
                               CoordinatorOutput& out) noexcept {
  const int n = static_cast<int>(size());
  out.a.setZero(n);
  out.eps.setZero(n);
  out.eps_rate.setZero(n);
  out.v.setZero(n);
  out.sigma.setZero(n);
  out.eps_x = 0.0;
  out.eps_f = 0.0;
  out.force_limited = false;
  out.reengaging = false;
  if (x.size() != n || v.size() != n || fhat.size() != n || !all_finite(x) || !all_finite(v) ||
      !all_finite(fhat)) {
    return false;
  }
  if (master_ >= 0 && slave_ >= 0) {
    out.eps_x = x(master_) - x(slave_);
    out.eps_f = fhat(master_) + fhat(slave_);
  }

  for (int j = 0; j < n; ++j) {
    const FunctionConfig& f = functions_[static_cast<std::size_t>(j)];
    const double eps_rate = space_.T.row(j).dot(v);
    out.eps_rate(j) = eps_rate;
    const SignalSample ref = evaluate(f.reference, t_s);
    double vj = 0.0;
    switch (f.kind) {
      case FunctionKind::force: vj = force_row(j, fhat, ref, out); break;
      case FunctionKind::position: vj = position_row(j, x, eps_rate, ref, out); break;
      case FunctionKind::impedance: vj = impedance_row(j, x, fhat, eps_rate, out); break;
    }
    out.v(j) = std::clamp(vj, -f.controller.limit, f.controller.limit);
  }
  reengage_pending_ = false;
  out.a.noalias() = space_.T_inv * out.v;
  return true;
}

double FunctionCoordinator::force_row(int j, const Vec& fhat, const SignalSample& ref,
                                      CoordinatorOutput& out) noexcept {
  const ControllerConfig& c = functions_[static_cast<std::size_t>(j)].controller;
  const double force = space_.T.row(j).dot(fhat);
  out.eps(j) = force;
  double error = force - ref.value;
  if (std::abs(error) > force_limit_N_) {
    error = std::copysign(force_limit_N_, error);
    out.force_limited = true;
  }
  return c.Kf * error;
}

double FunctionCoordinator::position_row(int j, const Vec& x, double eps_rate, SignalSample ref,
                                         CoordinatorOutput& out) noexcept {
  const ControllerConfig& c = functions_[static_cast<std::size_t>(j)].controller;
  const double eps = space_.T.row(j).dot(x);
  out.eps(j) = eps;
  // Re-engagement: the reference is offset to where the function is and
  // ramps back at a bounded rate.
  double& offset = ref_offset_[static_cast<std::size_t>(j)];
  if (reengage_pending_) offset = eps - ref.value;
  if (offset != 0.0) {
    const double step = reengage_rate_ * period_s_;
    ref.value += offset;
    ref.rate -= std::copysign(reengage_rate_, offset);
    offset = std::abs(offset) <= step ? 0.0 : offset - std::copysign(step, offset);
    out.reengaging = true;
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
      DiscreteMemory& m = memory_[static_cast<std::size_t>(j)];
      const double dsigma = m.started ? (sigma - m.sigma_prev) / period_s_ : 0.0;
      const double vj = std::clamp(m.v_prev + c.Ku * (dsigma + c.D * sigma), -c.limit, c.limit);
      m.v_prev = vj;
      m.sigma_prev = sigma;
      m.started = true;
      return vj;
    }
    case ControllerType::force:
    case ControllerType::impedance: break;
  }
  return 0.0;
}

double FunctionCoordinator::impedance_row(int j, const Vec& x, const Vec& fhat, double eps_rate,
                                          CoordinatorOutput& out) const noexcept {
  const ControllerConfig& c = functions_[static_cast<std::size_t>(j)].controller;
  const double eps = space_.T.row(j).dot(x);
  out.eps(j) = eps;
  // The force on the row: the nodes' estimates of the force on each
  // manipulator, projected on T_j (positive along +ε_j).
  const double force = space_.T.row(j).dot(fhat);
  return (force - c.virtual_damping_Ns_per_m * eps_rate -
          c.virtual_stiffness_N_per_m * (eps - c.rest)) /
         c.virtual_mass_kg;
}

}  // namespace teleop::control
