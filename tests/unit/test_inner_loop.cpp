// The nodes' inner loop (inner_period_s, docs/control.md "The inner loop"):
// at one inner step per period the in-process run is the single-rate loop
// bit for bit; at N inner steps the node and the plant run at period_s / N
// with the coordinator's command held, checked against closed forms; the
// configs the builders make; and the distributed processes' refusal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "shipped_scenarios.hpp"
#include "teleop/process/common.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
namespace control = teleop::control;
using teleop::test::load_shipped;

namespace {

// The in-process loop as it was before the inner loop (one node step and
// one plant period per coordinator tick), written out from the builders:
// what run_inprocess must still be at N = 1.
void run_single_rate(const scenario::Scenario& s, std::uint64_t ticks,
                     const std::function<void(const record::TickRecord&)>& sink) {
  const std::size_t n = s.manipulators.size();
  const std::unique_ptr<control::Plant> plant =
      scenario::make_plant(s, scenario::all_manipulators(s));
  std::vector<control::NodeController> nodes;
  std::vector<control::NodeSafety> safety;
  for (std::size_t i = 0; i < n; ++i) {
    nodes.emplace_back(scenario::node_config(s, i));
    safety.emplace_back(scenario::node_safety_config(s, i));
  }
  std::vector<control::NodeEstimate> estimates(n);
  control::FunctionCoordinator coordinator = scenario::make_coordinator(s);
  control::CoordinatorOutput out = coordinator.make_output();
  const int ni = static_cast<int>(n);
  control::Vec x(ni), v(ni), f(ni);
  std::vector<double> current(n, 0.0);
  record::TickRecord r;
  for (std::uint64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * s.period_s;
    for (std::size_t i = 0; i < n; ++i) {
      const control::NodeEstimate e = nodes[i].observe(plant->measured_position(i), current[i]);
      estimates[i] = e;
      x(static_cast<int>(i)) = e.x_m;
      v(static_cast<int>(i)) = e.v_m_s;
      f(static_cast<int>(i)) = e.fhat_ext_N;
      r.fhat[i] = e.fhat_ext_N;
      r.fdis[i] = e.fhat_dis_N;
    }
    coordinator.step(t, x, v, f, out);
    r.singular = out.singular;
    for (std::size_t i = 0; i < n; ++i) {
      const scenario::NodeActuation act =
          scenario::actuate_node(nodes[i], safety[i], t, 0.0, out.singular,
                                 out.a(static_cast<int>(i)), out.limit_flags(i), estimates[i]);
      current[i] = act.current_A;
      r.current[i] = act.current_A;
      r.accel[i] = act.accel_m_s2;
      r.mode[i] = static_cast<std::uint8_t>(act.mode);
      r.limits[i] = act.limits;
    }
    for (int j = 0; j < out.eps.size(); ++j) {
      r.eps[static_cast<std::size_t>(j)] = out.eps(j);
      r.dhat[static_cast<std::size_t>(j)] = out.dhat(j);
    }
    r.phase = out.phase;
    r.tick = k;
    r.t_s = t;
    r.eps_x = out.eps_x;
    r.eps_f = out.eps_f;
    for (std::size_t i = 0; i < n; ++i) process::record_truth(*plant, i, i, t, r);
    sink(r);
    plant->advance(t, current.data());
  }
}

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// The fields of two records that differ in any bit ("" when none).
std::string differing_fields(const record::TickRecord& a, const record::TickRecord& b) {
  std::string out;
  const auto check = [&](bool same, const char* name) {
    if (!same) out += std::string(out.empty() ? "" : ", ") + name;
  };
#define TELEOP_FIELD(f) check(same_bits(a.f, b.f), #f)
  TELEOP_FIELD(tick);
  TELEOP_FIELD(t_s);
  TELEOP_FIELD(x);
  TELEOP_FIELD(v);
  TELEOP_FIELD(fhat);
  TELEOP_FIELD(fdis);
  TELEOP_FIELD(current);
  TELEOP_FIELD(accel);
  TELEOP_FIELD(eps);
  TELEOP_FIELD(dhat);
  TELEOP_FIELD(has_operator);
  TELEOP_FIELD(x_h);
  TELEOP_FIELD(f_op);
  TELEOP_FIELD(has_environment);
  TELEOP_FIELD(x_e);
  TELEOP_FIELD(f_env);
  TELEOP_FIELD(contact);
  TELEOP_FIELD(penetration);
  TELEOP_FIELD(mode);
  TELEOP_FIELD(limits);
  TELEOP_FIELD(f_hand);
  TELEOP_FIELD(f_load);
  TELEOP_FIELD(has_load);
  TELEOP_FIELD(x_load);
  TELEOP_FIELD(v_load);
  TELEOP_FIELD(f_hand_load);
  TELEOP_FIELD(eps_x);
  TELEOP_FIELD(eps_f);
  TELEOP_FIELD(phase);
  TELEOP_FIELD(singular);
#undef TELEOP_FIELD
  return out;
}

std::vector<record::TickRecord> records_of(const scenario::Scenario& s, std::uint64_t ticks) {
  std::vector<record::TickRecord> out;
  process::InProcessOptions o;
  o.ticks = ticks;
  process::run_inprocess(s, o, [&](const record::TickRecord& r) { out.push_back(r); });
  return out;
}

// A pure mass (M = 0.2 kg, K_t = 1 N/A, no friction) pushed by a constant
// 0.5 N hand, its force function asking far more than the 1 A drive gives:
// the current saturates at I_max from the first tick, so the mass
// accelerates at a0 = (K_t I_max + F_h)/M = 7.5 m/s² throughout. The
// velocity filter's cutoff makes α_v = 1 (v is the difference quotient).
const std::string kSaturated = R"(name: saturated_mass
duration_s: 0.05
period_s: 0.001
plant_substeps: 4
manipulators:
  - id: arm
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    current_limit_A: 1.0
    observer: {velocity_cutoff_rad_s: 1.0e6, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 1000}
functions:
  - name: push
    kind: force
    coefficients: [1]
    reference: {type: constant, value: -1000.0}
    controller: {type: force, Kf: 100.0}
hand:
  - on: arm
    force: {type: constant, value: 0.5}
)";

constexpr double kMass = 0.2, kForceConstant = 1.0, kCurrent = 1.0, kHand = 0.5;
constexpr double kA0 = (kForceConstant * kCurrent + kHand) / kMass;

// The observer of cutoff g at step h on that motion: x_n = ½ a0 (n h)², so
// v_n = a0 (n − ½) h (n ≥ 1, v_0 = 0), and with the drive force K I from
// step 0 on the filter z_n = z_{n−1} + α (K I + g M v_n − z_{n−1}) is
//   z_n = z_p(n) + (1 − α)^n (z_0 − z_p(0)),  z_0 = 0,
//   z_p(n) = K I + g M a0 h (n − ½) − g M a0 h (1 − α)/α,
// so the estimate z_n − g M v_n converges as (1 − α)^n = exp(−g t_n) to
// K I − g M a0 h (1 − α)/α (→ K I − M a0 as g h → 0).
double observer_closed_form(double g, double h, std::uint64_t n) {
  if (n == 0) return 0.0;
  const double alpha = -std::expm1(-g * h);
  const double lag = g * kMass * kA0 * h * (1.0 - alpha) / alpha;
  const double drive = kForceConstant * kCurrent;
  const double zp0 = drive - 0.5 * g * kMass * kA0 * h - lag;
  return drive - lag + std::pow(1.0 - alpha, static_cast<double>(n)) * (0.0 - zp0);
}

}  // namespace

TEST(InnerLoop, OneInnerStepPerPeriodIsTheSingleRateLoopBitForBit) {
  for (const std::string name :
       {"default", "bilateral_function_dob", "thesis_three_legged", "thesis_grasp", "switching",
        "clutch", "pantograph_bilateral", "thesis_three_legged_function_dob"}) {
    SCOPED_TRACE(name);
    scenario::Scenario s = load_shipped(name);
    ASSERT_EQ(s.inner_steps(), 1);
    // The builders' periods are period_s itself, the same double.
    ASSERT_EQ(s.inner_period(), s.period_s);
    EXPECT_EQ(scenario::node_config(s, 0).period_s, s.period_s);
    EXPECT_EQ(scenario::node_safety_config(s, 0).period_s, s.period_s);
    std::vector<record::TickRecord> before;
    run_single_rate(s, 400, [&](const record::TickRecord& r) { before.push_back(r); });
    s.inner_period_s = s.period_s;  // written out: the same
    scenario::validate(s);
    for (const auto& now : {records_of(load_shipped(name), 400), records_of(s, 400)}) {
      ASSERT_EQ(now.size(), before.size());
      for (std::size_t k = 0; k < now.size(); ++k) {
        const std::string diff = differing_fields(now[k], before[k]);
        ASSERT_EQ(diff, "") << "tick " << k;
      }
    }
  }
}

TEST(InnerLoop, SaturatedMassMovesByHalfAT2AndTheObserversConvergeAtTheInnerRate) {
  for (const int steps : {10, 1}) {
    SCOPED_TRACE(steps);
    scenario::Scenario s = scenario::parse_scenario(kSaturated, "saturated.yaml");
    if (steps > 1) s.inner_period_s = s.period_s / steps;
    scenario::validate(s);
    ASSERT_EQ(s.inner_steps(), steps);
    const double h = s.period_s / steps;
    const std::vector<record::TickRecord> rows = records_of(s, s.ticks());
    ASSERT_EQ(rows.size(), 50u);  // one row per coordinator tick
    double worst_x = 0.0, worst_dob = 0.0, worst_rfob = 0.0;
    for (const record::TickRecord& r : rows) {
      const double t = static_cast<double>(r.tick) * s.period_s;
      ASSERT_EQ(r.t_s, t);
      ASSERT_EQ(r.current[0], kCurrent) << "tick " << r.tick;
      const std::uint64_t n = r.tick * static_cast<std::uint64_t>(steps);
      worst_x = std::max(worst_x, std::abs(r.x[0] - 0.5 * kA0 * t * t));
      worst_dob = std::max(worst_dob, std::abs(r.fdis[0] - observer_closed_form(500.0, h, n)));
      // The RFOB (no friction modelled) is the same filter at its cutoff, sign-reversed.
      worst_rfob = std::max(worst_rfob, std::abs(r.fhat[0] + observer_closed_form(1000.0, h, n)));
    }
    EXPECT_LT(worst_x, 1e-15);    // RK4 is exact on a quadratic: rounding of ~1 cm
    EXPECT_LT(worst_dob, 1e-10);  // rounding of the difference quotient, times g M
    EXPECT_LT(worst_rfob, 1e-10);
  }
  // Where the two step sizes settle (the DOB's lag on the ramp v = a0 t),
  // against K I − M a0 = −0.5 N: g h = 0.05 leaves 2.5 % of M a0 = 1.5 N
  // unseen, g h = 0.5 leaves 23 % (docs/control.md quotes these).
  EXPECT_NEAR(observer_closed_form(500.0, 1e-4, 100000), -0.46281, 1e-5);
  EXPECT_NEAR(observer_closed_form(500.0, 1e-3, 100000), -0.15612, 1e-5);
}

TEST(InnerLoop, NodesAndPlantRunAtTheInnerPeriod) {
  scenario::Scenario s = load_shipped("default");
  s.inner_period_s = 1e-4;
  scenario::validate(s);
  EXPECT_EQ(s.inner_steps(), 10);
  EXPECT_EQ(s.inner_period(), 0.001 / 10);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(scenario::node_config(s, i).period_s, s.inner_period());
    EXPECT_EQ(scenario::node_safety_config(s, i).period_s, s.inner_period());
  }
  const control::PlantConfig plant = scenario::plant_config(s, scenario::all_manipulators(s));
  EXPECT_EQ(plant.period_s, s.inner_period());
  EXPECT_EQ(plant.substeps, s.plant_substeps);  // RK4: plant_substeps per inner period

  // MuJoCo: the model's 0.1 ms timestep, plant_substeps (10) of them per period.
  scenario::Scenario p = load_shipped("pantograph_bilateral");
  ASSERT_EQ(p.plant_substeps, 10);
  for (const auto& [inner, substeps] : {std::pair{1e-4, 1}, std::pair{2e-4, 2}}) {
    p.inner_period_s = inner;
    scenario::validate(p);
    const control::MujocoJointPlantConfig c = scenario::mujoco_config(p);
    EXPECT_EQ(c.period_s, p.inner_period());
    EXPECT_EQ(c.substeps, substeps);
  }
  p.inner_period_s = 2.5e-4;  // 2.5 timesteps
  try {
    scenario::validate(p);
    ADD_FAILURE() << "validated";
  } catch (const scenario::ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "<scenario>: inner_period_s: expected a whole multiple of the model's timestep "
              "(period_s / plant_substeps = 1e-04 s), got 0.00025");
  }
}

TEST(InnerLoop, AMujocoPlantRunsTheInnerLoop) {
  // The pantograph pair at 0.1 ms inner steps: 100 ms run, finite, one row a tick.
  scenario::Scenario s = load_shipped("pantograph_bilateral");
  s.inner_period_s = 1e-4;
  scenario::validate(s);
  const std::vector<record::TickRecord> rows = records_of(s, 100);
  ASSERT_EQ(rows.size(), 100u);
  for (const record::TickRecord& r : rows) {
    for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
      ASSERT_TRUE(std::isfinite(r.x[i]) && std::isfinite(r.current[i])) << r.tick;
    }
  }
}

TEST(InnerLoop, InnerStepObservesThenActuatesTheHeldCommandAtItsAge) {
  const scenario::Scenario s = scenario::parse_scenario(kSaturated, "saturated.yaml");
  control::NodeController node(scenario::node_config(s, 0));
  control::NodeSafety safety(scenario::node_safety_config(s, 0));
  control::NodeController same(scenario::node_config(s, 0));
  control::NodeSafety same_safety(scenario::node_safety_config(s, 0));
  const scenario::HeldCommand held{2.0, false, control::limit_force};
  // Fresh: observe, then actuate_node with the held command.
  const scenario::NodeActuation a = scenario::inner_step(node, safety, 0.0, 0.0, held, 1e-6, 0.3);
  const control::NodeEstimate e = same.observe(1e-6, 0.3);
  const scenario::NodeActuation b =
      scenario::actuate_node(same, same_safety, 0.0, 0.0, false, 2.0, control::limit_force, e);
  EXPECT_EQ(a.current_A, b.current_A);
  EXPECT_EQ(a.accel_m_s2, 2.0);
  EXPECT_EQ(a.limits, control::limit_force);
  EXPECT_EQ(node.last_estimate().x_m, 1e-6);
  // Older than safety.hold_after_s (3 ms): the watchdog holds.
  const scenario::NodeActuation old =
      scenario::inner_step(node, safety, 0.001, 0.004, held, 1e-6, a.current_A);
  EXPECT_EQ(old.mode, control::NodeMode::hold);
  // The coordinator's HOLD request is held as well.
  control::NodeSafety fresh(scenario::node_safety_config(s, 0));
  const scenario::NodeActuation requested =
      scenario::inner_step(node, fresh, 0.002, 0.0, {2.0, true, 0u}, 1e-6, old.current_A);
  EXPECT_EQ(requested.mode, control::NodeMode::hold);
}

TEST(InnerLoop, TheDistributedProcessesRefuseAnInnerLoopOnADdsDrive) {
  scenario::Scenario s = load_shipped("default");
  EXPECT_NO_THROW(scenario::check_distributed(s));
  s.inner_period_s = s.period_s;
  EXPECT_NO_THROW(scenario::check_distributed(s));
  EXPECT_NO_THROW(process::validate_common_options({}, s));
  s.inner_period_s = 1e-4;
  const std::string message =
      "inner_period_s: 1e-04 s is 10 inner steps per period_s (0.001 s), but manipulators[0] "
      "has a dds drive, and plant_sim runs one step per period: give it a local drive (drive: "
      "local, or --drive local), or run it in process (teleop_sim)";
  for (const auto& check :
       std::vector<std::function<void()>>{[&] { scenario::check_distributed(s); },
                                          [&] { process::validate_common_options({}, s); }}) {
    try {
      check();
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
  // On local drives the nodes run it.
  for (auto& m : s.manipulators) m.drive = "local";
  EXPECT_NO_THROW(scenario::check_distributed(s));
}

TEST(InnerLoop, ShippedInnerLoopScenarioRunsTenInnerStepsWithTheThesisCutoffs) {
  const scenario::Scenario s = load_shipped("bilateral_inner_loop");
  EXPECT_EQ(s.inner_steps(), 10);
  EXPECT_EQ(s.period_s, 0.001);
  for (const scenario::ManipulatorSpec& m : s.manipulators) {
    EXPECT_NEAR(m.observer.velocity_cutoff_rad_s, 2.0 * M_PI * 500.0, 0.05);
    EXPECT_NEAR(m.observer.dob_cutoff_rad_s, 2.0 * M_PI * 500.0, 0.05);
    EXPECT_NEAR(m.observer.rfob_cutoff_rad_s, 2.0 * M_PI * 500.0, 0.05);
  }
  // Its drives are local: the distributed nodes run the inner loop.
  EXPECT_NO_THROW(scenario::check_distributed(s));
}
