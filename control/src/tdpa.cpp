#include "teleop/control/tdpa.hpp"

#include <cmath>

namespace teleop::control {

namespace {
// Below this |v| (m/s) a damper cannot dissipate a deficit in one tick
// without an unbounded coefficient; the coupling's output at such a speed
// is below kTiny·|F|·Ts (booked, and taken on the next tick with motion).
constexpr double kTiny = 1e-9;
}  // namespace

double TdpaPort::node_force(double force_N, double v_m_s, double remote_e_in_J) noexcept {
  damping_ = 0.0;
  const double out_W = force_N * v_m_s;  // > 0: the coupling works on the arm
  double applied = force_N;
  const double w = remote_e_in_J - e_out_ - (out_W > 0.0 ? out_W * dt_ : 0.0);
  if (control_ && w < 0.0 && out_W > 0.0 && std::abs(v_m_s) > kTiny) {
    damping_ = -w / (v_m_s * v_m_s * dt_);
    applied = force_N - damping_ * v_m_s;
    dissipated_ += -w;
  }
  const double p = applied * v_m_s;
  if (p > 0.0) {
    e_out_ += p * dt_;
  } else {
    e_in_ -= p * dt_;
  }
  w_ = remote_e_in_J - e_out_;
  return applied;
}

}  // namespace teleop::control
