#include "teleop/control/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace teleop::control {
namespace {

double sgn(double v) noexcept { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("plant: " + what);
}

}  // namespace

OperatorForce operator_force(const OperatorModel& m, double t_s, double x, double v) noexcept {
  const SignalSample h = evaluate(m.intent, t_s);
  return {h.value, m.stiffness_N_per_m * (h.value - x) + m.damping_Ns_per_m * (h.rate - v)};
}

EnvironmentForce environment_force(const EnvironmentModel& m, double t_s, double x,
                                   double v) noexcept {
  const SignalSample e = evaluate(m.obstacle, t_s);
  EnvironmentForce out{e.value, 0.0, false};
  if (x > e.value) {
    out.contact = true;
    const double push = m.stiffness_N_per_m * (x - e.value) + m.damping_Ns_per_m * (v - e.rate);
    out.f_env_N = -std::max(0.0, push);
  }
  return out;
}

PlantSimulator::PlantSimulator(PlantConfig config) : config_(std::move(config)) {
  const std::size_t n = config_.manipulators.size();
  require(n >= 1 && n <= static_cast<std::size_t>(kMaxManipulators),
          "need 1.." + std::to_string(kMaxManipulators) + " manipulators");
  require(std::isfinite(config_.period_s) && config_.period_s > 0.0, "period_s must be > 0");
  require(config_.substeps >= 1, "substeps must be >= 1");
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = config_.manipulators[i];
    const std::string at = "manipulator " + std::to_string(i) + ": ";
    require(std::isfinite(m.params.mass_kg) && m.params.mass_kg > 0.0, at + "mass_kg must be > 0");
    require(std::isfinite(m.params.force_constant_N_per_A) && m.params.force_constant_N_per_A > 0.0,
            at + "force_constant_N_per_A must be > 0");
    require(m.params.viscous_friction_Ns_per_m >= 0.0, at + "viscous friction must be >= 0");
    require(m.params.coulomb_friction_N >= 0.0, at + "coulomb friction must be >= 0");
    require(std::isfinite(m.initial_position_m), at + "initial_position_m must be finite");
    require(m.encoder_resolution_m >= 0.0, at + "encoder_resolution_m must be >= 0");
  }
  require(!config_.operator_on || *config_.operator_on < n, "operator manipulator out of range");
  require(!config_.environment_on || *config_.environment_on < n,
          "environment manipulator out of range");
  reset();
}

void PlantSimulator::reset() noexcept {
  for (std::size_t i = 0; i < size(); ++i) {
    x_[i] = config_.manipulators[i].initial_position_m;
    v_[i] = 0.0;
  }
}

double PlantSimulator::measured_position(std::size_t i) const noexcept {
  const double res = config_.manipulators[i].encoder_resolution_m;
  if (res <= 0.0) return x_[i];
  return res * std::round(x_[i] / res);
}

double PlantSimulator::external_force(std::size_t i, double t_s, double x,
                                      double v) const noexcept {
  double f = 0.0;
  if (config_.operator_on && *config_.operator_on == i) {
    f += operator_force(config_.op, t_s, x, v).f_op_N;
  }
  if (config_.environment_on && *config_.environment_on == i) {
    f += environment_force(config_.environment, t_s, x, v).f_env_N;
  }
  return f;
}

double PlantSimulator::acceleration(std::size_t i, double current, double t_s, double x,
                                    double v) const noexcept {
  const ManipulatorParams& p = config_.manipulators[i].params;
  return (p.force_constant_N_per_A * current - p.viscous_friction_Ns_per_m * v -
          p.coulomb_friction_N * sgn(v) + external_force(i, t_s, x, v)) /
         p.mass_kg;
}

PlantTruthSample PlantSimulator::truth(std::size_t i, double t_s) const noexcept {
  PlantTruthSample s;
  s.x_m = x_[i];
  s.v_m_s = v_[i];
  if (config_.operator_on && *config_.operator_on == i) {
    s.has_operator = true;
    s.op = operator_force(config_.op, t_s, x_[i], v_[i]);
    s.f_ext_N += s.op.f_op_N;
  }
  if (config_.environment_on && *config_.environment_on == i) {
    s.has_environment = true;
    s.env = environment_force(config_.environment, t_s, x_[i], v_[i]);
    s.f_ext_N += s.env.f_env_N;
  }
  return s;
}

void PlantSimulator::advance(double t_s, const double* currents_A) noexcept {
  const double h = config_.period_s / static_cast<double>(config_.substeps);
  for (std::size_t i = 0; i < size(); ++i) {
    const double u = std::isfinite(currents_A[i]) ? currents_A[i] : 0.0;
    double x = x_[i];
    double v = v_[i];
    for (int s = 0; s < config_.substeps; ++s) {
      const double t = t_s + static_cast<double>(s) * h;
      const double k1x = v;
      const double k1v = acceleration(i, u, t, x, v);
      const double k2x = v + 0.5 * h * k1v;
      const double k2v = acceleration(i, u, t + 0.5 * h, x + 0.5 * h * k1x, k2x);
      const double k3x = v + 0.5 * h * k2v;
      const double k3v = acceleration(i, u, t + 0.5 * h, x + 0.5 * h * k2x, k3x);
      const double k4x = v + h * k3v;
      const double k4v = acceleration(i, u, t + h, x + h * k3x, k4x);
      x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
      v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    x_[i] = x;
    v_[i] = v;
  }
}

}  // namespace teleop::control
