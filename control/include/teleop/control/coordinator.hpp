// The function coordinator (DESIGN.md §2): from every node's estimates it
// computes the functions ε = T x (position and impedance rows) or F = T F̂
// (force rows), runs one controller per function in function space, and maps the
// function-space accelerations back to the manipulators, a = T⁻¹ v.
//
// Real-time contract: step() is noexcept and allocates nothing.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "teleop/control/function_space.hpp"

namespace teleop::control {

struct CoordinatorOutput {
  Vec a;               // robot-space acceleration references (m/s²), one per manipulator
  Vec eps;             // T_j x for position and impedance rows (m), T_j F̂ for force rows (N)
  Vec eps_rate;        // T_j v (m/s)
  Vec v;               // function-space control outputs after saturation (m/s²)
  Vec sigma;           // sliding variable of smc/smc_discrete rows (m/s), else 0
  double eps_x = 0.0;  // x_m − x_s (bilateral indices set), else 0
  double eps_f = 0.0;  // F̂_m + F̂_s (bilateral indices set), else 0
  bool force_limited = false;  // a force function's error was clamped this tick
  bool reengaging = false;     // position references are still ramping back
};

class FunctionCoordinator {
 public:
  // Builds and checks T (throws FunctionSpaceError) and each controller's
  // gains (throws std::invalid_argument naming the function). master/slave
  // are the column indices used for the bilateral ε_x−, ε_F+ outputs, or −1.
  FunctionCoordinator(std::vector<FunctionConfig> functions, std::size_t n_manipulators,
                      double period_s, int master_index = -1, int slave_index = -1);

  // One tick at time t_s with the nodes' estimates (each of length n).
  // Non-finite inputs give a zero-acceleration output and return false.
  bool step(double t_s, const Vec& x, const Vec& v, const Vec& fhat,
            CoordinatorOutput& out) noexcept;

  void reset() noexcept;

  // Force limit function: each force function's error F_j − F_ref is
  // clamped to ±limit (N) before its controller (infinity: off).
  void set_force_limit(double limit_N) noexcept { force_limit_N_ = limit_N; }

  // Re-engagement after a HOLD: from the next step on, every position
  // function's reference is offset so that its error starts at zero, and
  // the offset returns to zero at `rate_m_per_s` (ε̇_ref carries the ramp),
  // so the functions converge back without a step. Controller memories are
  // reset.
  void begin_reengage(double rate_m_per_s) noexcept;
  std::size_t size() const noexcept { return space_.size(); }
  const FunctionSpace& space() const noexcept { return space_; }
  const std::vector<FunctionConfig>& functions() const noexcept { return functions_; }
  // A zero-sized output of the right dimension, for preallocation.
  CoordinatorOutput make_output() const;

 private:
  // One row's function-space output v_j: a force row's force control, or a
  // position row's controller (with the re-engagement offset), from the
  // row's value eps (written to out) and its rate.
  double force_row(int j, const Vec& fhat, const SignalSample& ref,
                   CoordinatorOutput& out) noexcept;
  double position_row(int j, const Vec& x, double eps_rate, SignalSample ref,
                      CoordinatorOutput& out) noexcept;
  // An impedance row's v_j = (T_j F̂ − B_v ε̇_j − K_v (ε_j − ε_0)) / M_v.
  double impedance_row(int j, const Vec& x, const Vec& fhat, double eps_rate,
                       CoordinatorOutput& out) const noexcept;

  struct DiscreteMemory {
    double v_prev = 0.0;
    double sigma_prev = 0.0;
    bool started = false;
  };

  std::vector<FunctionConfig> functions_;
  FunctionSpace space_;
  double period_s_;
  int master_;
  int slave_;
  std::array<DiscreteMemory, kMaxManipulators> memory_{};
  double force_limit_N_ = std::numeric_limits<double>::infinity();
  bool reengage_pending_ = false;
  double reengage_rate_ = 0.0;
  std::array<double, kMaxManipulators> ref_offset_{};
};

}  // namespace teleop::control
