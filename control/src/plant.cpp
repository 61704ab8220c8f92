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

// The force laws, given the signal's value and rate at the time in question.
OperatorForce operator_force_at(const OperatorModel& m, const SignalSample& h, double x,
                                double v) noexcept {
  return {h.value, m.stiffness_N_per_m * (h.value - x) + m.damping_Ns_per_m * (h.rate - v)};
}

EnvironmentForce environment_force_at(const EnvironmentModel& m, const SignalSample& e, double x,
                                      double v) noexcept {
  EnvironmentForce out;
  out.x_e_m = e.value;
  if (x > e.value) {
    out.penetration = true;
    const double push = m.stiffness_N_per_m * (x - e.value) + m.damping_Ns_per_m * (v - e.rate);
    out.f_env_N = -std::max(0.0, push);
    out.contact = out.f_env_N != 0.0;
  }
  return out;
}

// `signal` at the stage times t_s + j·half, j = 0..out.size() − 1.
void sample_stages(const Signal& signal, double t_s, double half,
                   std::vector<SignalSample>& out) noexcept {
  for (std::size_t j = 0; j < out.size(); ++j) {
    out[j] = evaluate(signal, t_s + static_cast<double>(j) * half);
  }
}

// One manipulator integrated over a period with the current u held (classic
// RK4); f_ext(j, x, v) is the external force at stage time t_j = t_s + j·h/2.
template <typename ExternalForce>
struct Lane {
  const ManipulatorParams& p;
  double viscous;  // B, plus the brake's damping while braking
  double u;
  double x;
  double v;
  ExternalForce f_ext;

  double acceleration(std::size_t j, double xs, double vs) const noexcept {
    return (p.force_constant_N_per_A * u - viscous * vs - p.coulomb_friction_N * sgn(vs) +
            f_ext(j, xs, vs)) /
           p.mass_kg;
  }

  // The RK4 step of substep s (stage times t_{2s}, t_{2s+1}, t_{2s+2}).
  void step(double h, int s) noexcept {
    const auto j = static_cast<std::size_t>(2 * s);
    const double k1x = v;
    const double k1v = acceleration(j, x, v);
    const double k2x = v + 0.5 * h * k1v;
    const double k2v = acceleration(j + 1, x + 0.5 * h * k1x, k2x);
    const double k3x = v + 0.5 * h * k2v;
    const double k3v = acceleration(j + 1, x + 0.5 * h * k2x, k3x);
    const double k4x = v + h * k3v;
    const double k4v = acceleration(j + 2, x + h * k3x, k4x);
    x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
};

// Integrates independent lanes side by side, substep by substep: each lane
// is one long dependency chain (through a division per stage), and the CPU
// overlaps the chains of the lanes in one loop body (flatten: with every
// call inlined, x and v stay in registers).
template <typename... Lanes>
[[gnu::flatten]] void integrate_period(double h, int substeps, Lanes&... lanes) noexcept {
  for (int s = 0; s < substeps; ++s) (lanes.step(h, s), ...);
}

}  // namespace

OperatorForce operator_force(const OperatorModel& m, double t_s, double x, double v) noexcept {
  return operator_force_at(m, evaluate(m.intent, t_s), x, v);
}

EnvironmentForce environment_force(const EnvironmentModel& m, double t_s, double x,
                                   double v) noexcept {
  return environment_force_at(m, evaluate(m.obstacle, t_s), x, v);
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
    require(std::isfinite(m.brake_damping_Ns_per_m) && m.brake_damping_Ns_per_m >= 0.0,
            at + "brake damping must be >= 0");
    require(m.params.coulomb_friction_N >= 0.0, at + "coulomb friction must be >= 0");
    require(std::isfinite(m.initial_position_m), at + "initial_position_m must be finite");
    require(m.encoder_resolution_m >= 0.0, at + "encoder_resolution_m must be >= 0");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double d = config_.manipulators[i].mount.direction;
    require(std::isfinite(config_.manipulators[i].mount.origin_m) && (d == 1.0 || d == -1.0),
            "manipulator " + std::to_string(i) + ": mount direction must be +1 or -1");
  }
  if (config_.load) {
    const LoadModel& l = *config_.load;
    require(std::isfinite(l.mass_kg) && l.mass_kg > 0.0, "load mass_kg must be > 0");
    require(std::isfinite(l.width_m) && l.width_m >= 0.0, "load width_m must be >= 0");
    require(std::isfinite(l.stiffness_N_per_m) && l.stiffness_N_per_m > 0.0,
            "load stiffness_N_per_m must be > 0");
    require(std::isfinite(l.damping_Ns_per_m) && l.damping_Ns_per_m >= 0.0,
            "load damping_Ns_per_m must be >= 0");
    require(std::isfinite(l.initial_position_m), "load initial_position_m must be finite");
  }
  for (const HandForce& h : config_.hands) {
    require(h.on == HandForce::kOnLoad ? config_.load.has_value()
                                       : (h.on >= 0 && static_cast<std::size_t>(h.on) < n),
            "a hand acts on nothing (manipulator out of range, or no load)");
    require(h.from_s >= 0.0 && h.to_s > h.from_s, "a hand needs 0 <= from_s < to_s");
  }
  require(!config_.operator_on || *config_.operator_on < n, "operator manipulator out of range");
  require(!config_.environment_on || *config_.environment_on < n,
          "environment manipulator out of range");
  const auto stages = 2 * static_cast<std::size_t>(config_.substeps) + 1;
  if (config_.operator_on) intent_at_stage_.resize(stages);
  if (config_.environment_on) obstacle_at_stage_.resize(stages);
  if (coupled()) hand_at_stage_.resize(stages * (n + 1));
  reset();
}

void PlantSimulator::reset() noexcept {
  for (std::size_t i = 0; i < size(); ++i) {
    x_[i] = config_.manipulators[i].initial_position_m;
    v_[i] = 0.0;
  }
  x_[size()] = config_.load ? config_.load->initial_position_m : 0.0;
  v_[size()] = 0.0;
  braking_ = {};
}

double PlantSimulator::load_contact(std::size_t i, double x, double v, double x_load,
                                    double v_load) const noexcept {
  if (!config_.load) return 0.0;
  const LoadModel& l = *config_.load;
  const Mount& m = config_.manipulators[i].mount;
  const double depth = m.direction * (m.origin_m + m.direction * x - x_load) + 0.5 * l.width_m;
  if (!(depth > 0.0)) return 0.0;
  const double rate = v - m.direction * v_load;
  return std::max(0.0, l.stiffness_N_per_m * depth + l.damping_Ns_per_m * rate);
}

double hand_force_on(const std::vector<HandForce>& hands, int on, double t_s) noexcept {
  double f = 0.0;
  for (const HandForce& h : hands) {
    if (h.on == on && t_s >= h.from_s && t_s < h.to_s) f += evaluate(h.force, t_s).value;
  }
  return f;
}

double PlantSimulator::hand_force(std::size_t i, double t_s) const noexcept {
  return hand_force_on(config_.hands, i == size() ? HandForce::kOnLoad : static_cast<int>(i), t_s);
}

double PlantSimulator::measured_position(std::size_t i) const noexcept {
  const double res = config_.manipulators[i].encoder_resolution_m;
  if (res <= 0.0) return x_[i];
  return res * std::round(x_[i] / res);
}

void PlantSimulator::set_braking(std::size_t i, bool on) noexcept {
  if (i < size()) braking_[i] = on;
}

double PlantSimulator::viscous(std::size_t i) const noexcept {
  const PlantManipulator& m = config_.manipulators[i];
  // B + 0.0 is B: a drive that is not braking integrates as before.
  return m.params.viscous_friction_Ns_per_m + (braking_[i] ? m.brake_damping_Ns_per_m : 0.0);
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
  if (coupled()) {
    s.f_hand_N = hand_force(i, t_s);
    s.f_ext_N += s.f_hand_N;
  }
  if (config_.load) {
    s.has_load = true;
    s.x_load_m = load_position();
    s.v_load_m_s = load_velocity();
    s.f_load_N = -load_contact(i, x_[i], v_[i], load_position(), load_velocity());
    s.f_ext_N += s.f_load_N;
    s.f_hand_load_N = hand_force(size(), t_s);
  }
  return s;
}

void PlantSimulator::advance(double t_s, const double* currents_A) noexcept {
  if (coupled()) {
    advance_coupled(t_s, currents_A);
  } else {
    advance_lanes(t_s, currents_A);
  }
}

void PlantSimulator::advance_coupled(double t_s, const double* currents_A) noexcept {
  const std::size_t n = size();
  const std::size_t bodies = n + 1;  // the load's slot is used only with a load
  const int substeps = config_.substeps;
  const double h = config_.period_s / static_cast<double>(substeps);
  const double half = 0.5 * h;
  sample_stages(config_.op.intent, t_s, half, intent_at_stage_);
  sample_stages(config_.environment.obstacle, t_s, half, obstacle_at_stage_);
  const std::size_t stages = hand_at_stage_.size() / bodies;
  for (std::size_t j = 0; j < stages; ++j) {
    const double t = t_s + static_cast<double>(j) * half;
    for (std::size_t b = 0; b < bodies; ++b) hand_at_stage_[j * bodies + b] = hand_force(b, t);
  }
  std::array<double, kMaxManipulators> u{};
  for (std::size_t i = 0; i < n; ++i) u[i] = std::isfinite(currents_A[i]) ? currents_A[i] : 0.0;
  using State = std::array<double, kMaxManipulators + 1>;
  const bool load = config_.load.has_value();
  // The accelerations of every body at stage j for positions x and velocities v.
  const auto accelerations = [&](std::size_t j, const State& x, const State& v, State& a) {
    double on_load = 0.0 + hand_at_stage_[j * bodies + n];
    for (std::size_t i = 0; i < n; ++i) {
      const ManipulatorParams& p = config_.manipulators[i].params;
      double f = 0.0;
      if (config_.operator_on == i) {
        f += operator_force_at(config_.op, intent_at_stage_[j], x[i], v[i]).f_op_N;
      }
      if (config_.environment_on == i) {
        f += environment_force_at(config_.environment, obstacle_at_stage_[j], x[i], v[i]).f_env_N;
      }
      f += hand_at_stage_[j * bodies + i];
      if (load) {
        const double contact = load_contact(i, x[i], v[i], x[n], v[n]);
        f -= contact;
        on_load += config_.manipulators[i].mount.direction * contact;
      }
      a[i] = (p.force_constant_N_per_A * u[i] - viscous(i) * v[i] -
              p.coulomb_friction_N * sgn(v[i]) + f) /
             p.mass_kg;
    }
    a[n] = load ? on_load / config_.load->mass_kg : 0.0;
  };
  State x = x_, v = v_;
  State k1v{}, k2v{}, k3v{}, k4v{}, xs{}, vs{};
  for (int s = 0; s < substeps; ++s) {
    const auto j = static_cast<std::size_t>(2 * s);
    accelerations(j, x, v, k1v);
    for (std::size_t b = 0; b < bodies; ++b) {
      xs[b] = x[b] + 0.5 * h * v[b];
      vs[b] = v[b] + 0.5 * h * k1v[b];
    }
    const State k2x = vs;
    accelerations(j + 1, xs, vs, k2v);
    for (std::size_t b = 0; b < bodies; ++b) {
      xs[b] = x[b] + 0.5 * h * k2x[b];
      vs[b] = v[b] + 0.5 * h * k2v[b];
    }
    const State k3x = vs;
    accelerations(j + 1, xs, vs, k3v);
    for (std::size_t b = 0; b < bodies; ++b) {
      xs[b] = x[b] + h * k3x[b];
      vs[b] = v[b] + h * k3v[b];
    }
    const State k4x = vs;
    accelerations(j + 2, xs, vs, k4v);
    for (std::size_t b = 0; b < bodies; ++b) {
      x[b] += h / 6.0 * (v[b] + 2.0 * k2x[b] + 2.0 * k3x[b] + k4x[b]);
      v[b] += h / 6.0 * (k1v[b] + 2.0 * k2v[b] + 2.0 * k3v[b] + k4v[b]);
    }
  }
  x_ = x;
  v_ = v;
}

void PlantSimulator::advance_lanes(double t_s, const double* currents_A) noexcept {
  const int substeps = config_.substeps;
  const double h = config_.period_s / static_cast<double>(substeps);
  const double half = 0.5 * h;
  sample_stages(config_.op.intent, t_s, half, intent_at_stage_);
  sample_stages(config_.environment.obstacle, t_s, half, obstacle_at_stage_);
  const auto f_op = [this](std::size_t j, double x, double v) {
    return operator_force_at(config_.op, intent_at_stage_[j], x, v).f_op_N;
  };
  const auto f_env = [this](std::size_t j, double x, double v) {
    return environment_force_at(config_.environment, obstacle_at_stage_[j], x, v).f_env_N;
  };
  // Calls `fn` with the lane of manipulator i. The external force is chosen
  // here, once per manipulator, not per stage; it is summed from 0.0 as in
  // truth() (0.0 + f turns −0.0 into +0.0).
  const auto with_lane = [&](std::size_t i, auto&& fn) {
    const ManipulatorParams& p = config_.manipulators[i].params;
    const double u = std::isfinite(currents_A[i]) ? currents_A[i] : 0.0;
    const double b = viscous(i);
    const auto lane = [&](auto f_ext) {
      return Lane<decltype(f_ext)>{p, b, u, x_[i], v_[i], f_ext};
    };
    const bool has_op = config_.operator_on == i;
    const bool has_env = config_.environment_on == i;
    if (has_op && has_env) {
      fn(lane(
          [&](std::size_t j, double x, double v) { return 0.0 + f_op(j, x, v) + f_env(j, x, v); }));
    } else if (has_op) {
      fn(lane([&](std::size_t j, double x, double v) { return 0.0 + f_op(j, x, v); }));
    } else if (has_env) {
      fn(lane([&](std::size_t j, double x, double v) { return 0.0 + f_env(j, x, v); }));
    } else {
      fn(lane([](std::size_t, double, double) { return 0.0; }));
    }
  };
  const auto store = [this](std::size_t i, const auto& lane) {
    x_[i] = lane.x;
    v_[i] = lane.v;
  };
  // Two manipulators at a time, so that their stage chains overlap.
  const std::size_t n = size();
  for (std::size_t i = 0; i < n; i += 2) {
    if (i + 1 < n) {
      with_lane(i, [&](auto a) {
        with_lane(i + 1, [&](auto b) {
          integrate_period(h, substeps, a, b);
          store(i, a);
          store(i + 1, b);
        });
      });
    } else {
      with_lane(i, [&](auto a) {
        integrate_period(h, substeps, a);
        store(i, a);
      });
    }
  }
}

}  // namespace teleop::control
