// Node safety layer: graded watchdog, HOLD behaviour, blended transitions,
// limit functions; coordinator re-engagement and force limit.
#include "teleop/control/node_safety.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/scenario/builders.hpp"

using namespace teleop::control;

namespace {

NodeSafetyConfig config(bool master) {
  NodeSafetyConfig c;
  c.master = master;
  c.nominal_mass_kg = 0.5;
  return c;
}

NodeEstimate at(double x, double v = 0.0, double f = 0.0) {
  NodeEstimate e;
  e.x_m = x;
  e.v_m_s = v;
  e.fhat_ext_N = f;
  return e;
}

}  // namespace

TEST(NodeSafety, GradesActiveHoldSafeByCommandAge) {
  NodeSafety s(config(false));
  EXPECT_EQ(s.step(0.0, 0.0, false, 1.0, at(0)).mode, NodeMode::active);
  EXPECT_EQ(s.step(0.001, 0.003, false, 1.0, at(0)).mode, NodeMode::active);  // at the limit
  EXPECT_EQ(s.step(0.002, 0.004, false, 1.0, at(0)).mode, NodeMode::hold);
  const SafetyDecision safe = s.step(0.003, 0.051, false, 1.0, at(0));
  EXPECT_EQ(safe.mode, NodeMode::safe);
  EXPECT_TRUE(safe.zero_current);
  EXPECT_EQ(s.step(0.004, 0.0, false, 1.0, at(0)).mode, NodeMode::active);  // command back
  EXPECT_EQ(s.step(0.005, 0.0, true, 1.0, at(0)).mode, NodeMode::hold);     // coordinator asks
}

TEST(NodeSafety, WatchdogOffNeverHoldsOnAge) {
  NodeSafetyConfig c = config(false);
  c.watchdog = false;
  NodeSafety s(c);
  EXPECT_EQ(s.step(0.0, 10.0, false, 1.0, at(0)).mode, NodeMode::active);
}

TEST(NodeSafety, TransitionsBlendWithoutAStep) {
  // From a commanded 5 m/s² into HOLD (target: the hold law, 0 at rest):
  // the applied acceleration moves linearly over ramp_s, never jumping.
  NodeSafetyConfig c = config(false);
  c.ramp_s = 0.01;
  c.brake_after_s = 1.0;  // no brake stage (that one is a step by design)
  NodeSafety s(c);
  double a = s.step(0.0, 0.0, false, 5.0, at(0)).accel_m_s2;
  EXPECT_DOUBLE_EQ(a, 5.0);
  double max_step = 0.0;
  for (int k = 1; k <= 20; ++k) {
    const double next = s.step(k * 1e-3, 1.0 * (k > 0) * 0.004, false, 5.0, at(0)).accel_m_s2;
    max_step = std::max(max_step, std::abs(next - a));
    a = next;
  }
  EXPECT_NEAR(a, 0.0, 1e-12);
  EXPECT_LE(max_step, 5.0 * 1e-3 / c.ramp_s + 1e-12);  // 5 m/s² spread over 10 ticks
}

TEST(NodeSafety, SlaveHoldsWhereHoldBeganAndMasterMovesFreely) {
  NodeSafety slave(config(false));
  slave.step(0.0, 0.0, true, 0.0, at(0.02));  // HOLD (requested) at x = 2 cm
  // After the blend, a displaced slave is pulled back to 2 cm and damped.
  const double a = slave.step(1.0, 0.0, true, 0.0, at(0.021, 0.1)).accel_m_s2;
  EXPECT_NEAR(a, 400.0 * (0.02 - 0.021) - 40.0 * 0.1, 1e-12);

  NodeSafety master(config(true));
  master.step(0.0, 0.01, false, 0.0, at(0.0));  // HOLD on a 10 ms old command
  // Master in HOLD: accelerates along the operator's force as its own mass,
  // whatever the (stale) command says: no force feedback.
  EXPECT_NEAR(master.step(1.0, 0.01, false, -50.0, at(0.0, 0.0, 2.0)).accel_m_s2, 2.0 / 0.5, 1e-12);
}

namespace {
// A slave's watchdog HOLD at 1 kHz: ticks k ≥ 1 with the command k ms old.
struct Silence {
  NodeSafety s;
  int k = 0;
  explicit Silence(const NodeSafetyConfig& c) : s(c) {
    (void)s.step(0.0, 0.0, false, 2.0, at(0.0));  // active, commanded 2 m/s²
  }
  SafetyDecision tick(const NodeEstimate& e, double age_extra_s = 0.0) {
    ++k;
    return s.step(k * 1e-3, k * 1e-3 + age_extra_s, false, 2.0, e);
  }
};
}  // namespace

TEST(NodeSafety, SlaveBrakesAtOnceAfterBrakeAfterTicksOfSilentHold) {
  NodeSafetyConfig c = config(false);
  c.brake_after_s = 0.005;
  Silence q(c);
  // HOLD from the 4th tick (age 4 ms > 3 ms); its first 5 ticks blend from
  // the 2 m/s² it had towards the hold law, the 6th brakes.
  for (int k = 1; k <= 8; ++k) {
    const double x = 1e-4 * k, v = 0.03;
    const SafetyDecision d = q.tick(at(x, v));
    if (k < 4) {
      EXPECT_EQ(d.mode, NodeMode::active) << k;
    } else if (k < 9) {
      EXPECT_EQ(d.mode, NodeMode::hold) << k;
    }
    EXPECT_EQ(q.s.braking(), k >= 9) << k;
    if (k >= 4) {
      const double lambda = (k - 4) * 1e-3 / c.ramp_s;
      const double hold_law = 400.0 * (4e-4 - x) - 40.0 * v;
      EXPECT_NEAR(d.accel_m_s2, (1.0 - lambda) * 2.0 + lambda * hold_law, 1e-9) << k;
    }
  }
  // The 9th tick (the 6th in HOLD): the brake, a step, around where it began.
  const double w = c.brake_rate_rad_s;
  SafetyDecision d = q.tick(at(9e-4, 0.03));
  EXPECT_TRUE(q.s.braking());
  EXPECT_NEAR(d.accel_m_s2, -2.0 * w * 0.03, 1e-12);
  d = q.tick(at(9.5e-4, 0.01));
  EXPECT_NEAR(d.accel_m_s2, w * w * (9e-4 - 9.5e-4) - 2.0 * w * 0.01, 1e-12);
  // SAFE still comes at safe_after_s, and then there is no current at all.
  for (int k = 11; k <= 50; ++k) EXPECT_EQ(q.tick(at(9e-4)).mode, NodeMode::hold) << k;
  EXPECT_TRUE(q.tick(at(9e-4)).zero_current);
}

TEST(NodeSafety, AMachineStallTheNodeSleptThroughDoesNotCountTowardsTheBrake) {
  // The node's ticks are what count: a 20 ms jump of the age between two of
  // them (the whole machine stopped) is one HOLD tick, not twenty.
  NodeSafetyConfig c = config(false);
  Silence q(c);
  EXPECT_EQ(q.tick(at(0.0), 0.020).mode, NodeMode::hold);
  for (int k = 0; k < 4; ++k) (void)q.tick(at(0.0), 0.020);
  EXPECT_FALSE(q.s.braking());  // 5 HOLD ticks: brake_after_s is 5 ms
  (void)q.tick(at(0.0), 0.020);
  EXPECT_TRUE(q.s.braking());
}

TEST(NodeSafety, OnlyASilentSlaveBrakes) {
  // A HOLD the coordinator asks for (its commands are fresh) holds with the
  // hold law however long it lasts; a master in HOLD always moves freely.
  NodeSafety slave(config(false));
  for (int k = 0; k < 100; ++k) (void)slave.step(k * 1e-3, 0.0, true, 0.0, at(0.0));
  EXPECT_FALSE(slave.braking());
  EXPECT_NEAR(slave.step(0.1, 0.0, true, 0.0, at(1e-3, 0.1)).accel_m_s2, 400.0 * -1e-3 - 40.0 * 0.1,
              1e-12);
  Silence master(config(true));
  for (int k = 0; k < 40; ++k) (void)master.tick(at(0.0, 0.0, 1.0));
  EXPECT_FALSE(master.s.braking());
  EXPECT_NEAR(master.tick(at(0.0, 0.0, 1.0)).accel_m_s2, 1.0 / 0.5, 1e-12);
}

TEST(NodeSafety, FreshCommandsEndTheBrakeAndTheCountStartsAgain) {
  NodeSafetyConfig c = config(false);
  c.brake_after_s = 0.0;  // brake on the first HOLD tick
  Silence q(c);
  for (int k = 0; k < 4; ++k) (void)q.tick(at(0.0, 0.02));
  EXPECT_TRUE(q.s.braking());
  const double braking = -2.0 * c.brake_rate_rad_s * 0.02;
  // Back to ACTIVE: blend from the brake's last acceleration (no step).
  const SafetyDecision d = q.s.step(0.005, 0.0, false, 2.0, at(0.0, 0.02));
  EXPECT_EQ(d.mode, NodeMode::active);
  EXPECT_FALSE(q.s.braking());
  EXPECT_NEAR(d.accel_m_s2, braking, 1e-12);
}

TEST(NodeSafety, RefusesANegativeBrakeDelay) {
  NodeSafetyConfig bad = config(false);
  bad.brake_after_s = -1e-3;
  EXPECT_THROW(NodeSafety{bad}, std::invalid_argument);
}

TEST(NodeSafety, WorkspaceWallsPushBackAndNeverPullOutward) {
  NodeSafetyConfig c = config(false);
  c.workspace_min_m = -0.1;
  c.workspace_max_m = 0.1;
  NodeSafety s(c);
  // Beyond the upper wall and commanded further out: the wall wins.
  SafetyDecision d = s.step(0.0, 0.0, false, 10.0, at(0.11, 0.0));
  EXPECT_TRUE(d.limits & limit_workspace);
  EXPECT_NEAR(d.accel_m_s2, -2500.0 * 0.01, 1e-12);
  // Beyond it but commanded back inward harder than the wall: allowed.
  d = s.step(0.001, 0.0, false, -100.0, at(0.11, 0.0));
  EXPECT_DOUBLE_EQ(d.accel_m_s2, -100.0);
  d = s.step(0.002, 0.0, false, -10.0, at(-0.12, 0.0));
  EXPECT_NEAR(d.accel_m_s2, 2500.0 * 0.02, 1e-12);
  EXPECT_EQ(s.step(0.003, 0.0, false, 1.0, at(0.0)).limits, 0u);
}

TEST(NodeSafety, VelocityLimitBrakesOnlyBeyondTheLimit) {
  NodeSafety s(config(false));
  SafetyDecision d = s.step(0.0, 0.0, false, 3.0, at(0.0, 2.5));
  EXPECT_TRUE(d.limits & limit_velocity);
  EXPECT_NEAR(d.accel_m_s2, -100.0 * 0.5, 1e-12);
  d = s.step(0.001, 0.0, false, 3.0, at(0.0, 1.5));
  EXPECT_EQ(d.limits, 0u);
  EXPECT_DOUBLE_EQ(d.accel_m_s2, 3.0);
}

TEST(NodeSafety, HeldSlaveComesToRestWithinAMillimetre) {
  // A slave moving at 5 cm/s when HOLD begins: the hold loop stops it close
  // to where HOLD began (closed loop with the plant and the node).
  PlantConfig pc;
  pc.manipulators = {{{0.2, 1.0, 0.5, 0.0}, 0.0, 0.0, {}}};
  pc.period_s = 1e-3;
  PlantSimulator plant(pc);
  NodeConfig nc;
  nc.nominal = {0.2, 1.0, 0.5, 0.0};
  nc.current_limit_A = 50.0;
  NodeController node(nc);
  NodeSafety safety(config(false));
  double i = 0.0, x_hold = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 1e-3;
    const NodeEstimate e = node.observe(plant.measured_position(0), i);
    const bool hold = k >= 1000;
    if (k == 1000) x_hold = e.x_m;
    const double a_task = 0.05 * std::cos(t) + 0.0;  // drives ~5 cm/s
    const SafetyDecision d =
        safety.step(t, 0.0, hold, k < 1000 ? a_task + (0.05 - e.v_m_s) * 20 : 0, e);
    i = d.zero_current ? node.actuate_zero() : node.actuate(d.accel_m_s2);
    plant.advance(t, &i);
  }
  EXPECT_LT(std::abs(plant.position(0) - x_hold), 1e-3);
  EXPECT_LT(std::abs(plant.velocity(0)), 1e-4);
}

TEST(NodeSafety, StepAllocatesNothing) {
  NodeSafety s(config(true));
  const long n = teleop::test::allocations_during([&] {
    for (int k = 0; k < 1000; ++k)
      s.step(k * 1e-3, (k % 100) * 1e-3, false, 1.0, at(0.0, 0.1, 1.0));
  });
  EXPECT_EQ(n, 0);
}

TEST(Reengagement, StartsFromTheActualErrorAndRampsBackAtTheRate) {
  FunctionConfig f;
  f.name = "p";
  f.coefficients = {1.0};
  f.controller.type = ControllerType::smc;
  f.controller.C = 40;
  f.controller.D = 100;
  f.controller.limit = 1e9;
  FunctionCoordinator c({f}, 1, 1e-3);
  CoordinatorOutput out = c.make_output();
  Vec x(1), v(1), fh(1);
  x << 0.01;  // 1 cm off its zero reference when re-engaging
  v << 0.0;
  fh << 0.0;
  c.step(0.0, x, v, fh, out);
  const double cold = out.v(0);  // a plain step: D·C·(−1 cm)
  EXPECT_NEAR(cold, -40.0, 1e-9);
  c.begin_reengage(0.02);
  c.step(0.001, x, v, fh, out);
  EXPECT_TRUE(out.reengaging);
  // Error zero at re-engagement: only the ramp's rate term acts (σ = 0.02).
  EXPECT_NEAR(out.v(0), (40.0 + 100.0) * -0.02, 1e-9);
  // The offset shrinks by rate·Ts per tick down to rate·kReengageTailS
  // (1 mm): 9 mm at 0.02 m/s, 450 ticks; then by offset·Ts/kReengageTailS,
  // × (1 − 0.02) a tick, from 1 mm to 1 nm: ln(1e6)/−ln(0.98) = 684 ticks.
  // So the reference's rate reaches 0 without a step: the largest change of
  // v in a tick stays that of the ramp's own D·C·rate·Ts = 0.08 m/s², where a
  // plain ramp ended with a step of (C + D)·rate = 2.8 m/s².
  int ticks = 1;
  double last = out.v(0), largest_step = 0.0;
  while (out.reengaging && ticks < 3000) {
    c.step(0.001 * ++ticks, x, v, fh, out);
    largest_step = std::max(largest_step, std::abs(out.v(0) - last));
    last = out.v(0);
  }
  EXPECT_NEAR(ticks, 450 + 684, 3);
  EXPECT_LT(largest_step, 0.081);
  EXPECT_NEAR(out.v(0), cold, 1e-5);  // back at the plain step's value
}

TEST(ForceLimit, ClampsTheForceErrorAndFlagsIt) {
  FunctionConfig f;
  f.name = "force";
  f.kind = FunctionKind::force;
  f.coefficients = {1.0};
  f.controller.type = ControllerType::force;
  f.controller.Kf = 2.0;
  FunctionCoordinator c({f}, 1, 1e-3);
  c.set_force_limit(1.0);
  CoordinatorOutput out = c.make_output();
  Vec x(1), v(1), fh(1);
  x << 0.0;
  v << 0.0;
  fh << 5.0;
  c.step(0.0, x, v, fh, out);
  EXPECT_DOUBLE_EQ(out.v(0), 2.0);
  EXPECT_TRUE(out.force_limited);
  fh << 0.5;
  c.step(0.0, x, v, fh, out);
  EXPECT_DOUBLE_EQ(out.v(0), 1.0);
  EXPECT_FALSE(out.force_limited);
}

TEST(NodeSafety, PerManipulatorWorkspaceOverridesTheSafetyDefault) {
  // manipulators[i].workspace_max_m narrows the wall for that manipulator only.
  teleop::scenario::Scenario s =
      teleop::scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/default.yaml");
  s.manipulators[1].workspace_max_m = 0.03;
  teleop::scenario::validate(s);
  const NodeSafetyConfig slave = teleop::scenario::node_safety_config(s, 1);
  const NodeSafetyConfig master = teleop::scenario::node_safety_config(s, 0);
  EXPECT_DOUBLE_EQ(slave.workspace_max_m, 0.03);
  EXPECT_DOUBLE_EQ(master.workspace_max_m, s.safety.workspace_max_m);
  s.manipulators[1].workspace_max_m = -2.0;  // below the minimum
  EXPECT_THROW(teleop::scenario::validate(s), teleop::scenario::ScenarioError);
}
