// A load between two manipulators and hands (thesis §3.2.3–3.2.4): the
// plant's contact law, momentum and statics, the scenario keys and their
// errors, and the bars of thesis_grasp, thesis_grasp_inertia and
// thesis_switching.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scenario_error.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/trace.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/scenario.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;

namespace {

// Two frictionless 0.5 kg arms facing each other across a 40 g load:
// arm 0 at the origin pointing +, arm 1 at 0.1 m pointing −.
control::PlantConfig two_arms_and_load(double load_damping) {
  control::PlantConfig c;
  c.period_s = 1e-3;
  c.substeps = 10;
  c.manipulators = {{{0.5, 2.0, 0.0, 0.0}, 0.0, 0.0, {0.0, 1.0}},
                    {{0.5, 2.0, 0.0, 0.0}, 0.0, 0.0, {0.1, -1.0}}};
  c.load = control::LoadModel{0.04, 0.06, 3000.0, load_damping, 0.05};
  return c;
}

// World momentum: arms along their mounts, the load along the axis.
double momentum(const control::PlantSimulator& p) {
  double sum = p.config().load->mass_kg * p.load_velocity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& m = p.config().manipulators[i];
    sum += m.params.mass_kg * m.mount.direction * p.velocity(i);
  }
  return sum;
}

using teleop::test::replaced;
using teleop::test::shipped_text;

std::vector<record::TickRecord> run(const scenario::Scenario& s) {
  std::vector<record::TickRecord> rows;
  rows.reserve(s.ticks());
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) { rows.push_back(r); });
  return rows;
}

// The rows with from_s <= t < to_s.
template <typename Fn>
void over(const std::vector<record::TickRecord>& rows, double from_s, double to_s, Fn fn) {
  for (const record::TickRecord& r : rows) {
    if (r.t_s >= from_s - 1e-9 && r.t_s < to_s - 1e-9) fn(r);
  }
}

// The largest tick-to-tick change of either commanded acceleration within
// ±50 ms of t_s.
double largest_step_near(const std::vector<record::TickRecord>& rows, double t_s) {
  double worst = 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (std::abs(rows[k].t_s - t_s) > 0.05 + 1e-9 || std::abs(rows[k - 1].t_s - t_s) > 0.05 + 1e-9)
      continue;
    for (int i = 0; i < 2; ++i)
      worst = std::max(worst, std::abs(rows[k].accel[i] - rows[k - 1].accel[i]));
  }
  return worst;
}

}  // namespace

TEST(LoadPlant, MomentumChangesByTheHandsImpulseOnly) {
  // Arm 0 is pushed into the load by hand (1 N for 50 ms); the load hits
  // arm 1, the contacts are damped. Every contact force is internal: once
  // the hand lets go, the world momentum stays at its impulse to round-off.
  // (RK4 weighs the hand's last stage, at t = 50 ms where it is off, by
  // h/6: the impulse integrated is 0.05 − h/6 N·s.)
  control::PlantConfig c = two_arms_and_load(20.0);
  c.hands = {{0, control::constant_signal(1.0), 0.0, 0.05}};
  control::PlantSimulator p(c);
  const double zero[2] = {0.0, 0.0};
  const double h = c.period_s / c.substeps;
  double peak_contact = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = 1e-3 * k;
    peak_contact = std::max(peak_contact, -p.truth(1, t).f_load_N);
    if (k > 50) {
      ASSERT_NEAR(momentum(p), 0.05 - h / 6.0, 1e-12) << "t " << t;
    }
    p.advance(t, zero);
  }
  EXPECT_GT(peak_contact, 0.1);  // the load did reach arm 1
}

TEST(LoadPlant, SqueezedLoadSettlesAtForceOverStiffness) {
  // Both arms pressed inward with K_t I = 1.2 N: at rest each face is
  // compressed by 1.2 / 3000 = 0.4 mm and each arm reads −1.2 N from it.
  control::PlantSimulator p(two_arms_and_load(30.0));
  const double push[2] = {0.6, 0.6};  // 2 N/A · 0.6 A
  for (int k = 0; k < 20000; ++k) p.advance(1e-3 * k, push);
  // Contact at x = 0.02 m (faces at 0.02 and 0.08 m).
  EXPECT_NEAR(p.position(0), 0.02 + 0.0004, 1e-9);
  EXPECT_NEAR(p.position(1), 0.02 + 0.0004, 1e-9);
  EXPECT_NEAR(p.load_position(), 0.05, 1e-9);
  const control::PlantTruthSample t = p.truth(0, 20.0);
  EXPECT_TRUE(t.has_load);
  EXPECT_NEAR(t.f_load_N, -1.2, 1e-6);
  EXPECT_NEAR(t.f_ext_N, -1.2, 1e-6);
}

TEST(LoadPlant, ContactIsOneSidedAndFollowsTheMount) {
  control::PlantSimulator p(two_arms_and_load(0.0));
  // Arm 1 (pointing −) at x = 0.021 is at w = 0.079, 1 mm into the upper
  // face (0.08): pushed back along its own −x by 3000 · 0.001 = 3 N.
  EXPECT_NEAR(p.load_contact(1, 0.021, 0.0, 0.05, 0.0), 3.0, 1e-9);
  EXPECT_EQ(p.load_contact(1, 0.019, 0.0, 0.05, 0.0), 0.0);  // 1 mm short of it
  EXPECT_NEAR(p.load_contact(0, 0.021, 0.0, 0.05, 0.0), 3.0, 1e-9);
  // Pulling away faster than the spring pushes: no pull (compression only).
  control::PlantConfig c = two_arms_and_load(100.0);
  control::PlantSimulator damped(c);
  EXPECT_EQ(damped.load_contact(0, 0.021, -1.0, 0.05, 0.0), 0.0);
}

TEST(LoadPlant, RejectsBadMountsAndHandsOnNothing) {
  control::PlantConfig c = two_arms_and_load(0.0);
  c.manipulators[1].mount.direction = 0.0;
  EXPECT_THROW(control::PlantSimulator{c}, std::invalid_argument);
  c = two_arms_and_load(0.0);
  c.hands = {{5, control::constant_signal(1.0), 0.0, 1.0}};
  EXPECT_THROW(control::PlantSimulator{c}, std::invalid_argument);
  c.load.reset();
  c.hands = {{control::HandForce::kOnLoad, control::constant_signal(1.0), 0.0, 1.0}};
  EXPECT_THROW(control::PlantSimulator{c}, std::invalid_argument);
}

TEST(LoadScenario, BadInputNamesTheKeyPath) {
  const std::string text = shipped_text("thesis_grasp");
  const auto error = [&](const std::string& from, const std::string& to) {
    return teleop::test::scenario_error(replaced(text, from, to), "g.yaml");
  };
  EXPECT_NE(error("mount: {origin_m: 0.1, direction: -1}", "mount: {origin_m: 0.1, direction: 0}")
                .find("manipulators[1].mount.direction: expected +1 or -1, got 0"),
            std::string::npos);
  EXPECT_NE(error("  width_m: 0.09", "  width_m: 0.12")
                .find("load.width_m: expected a width that "
                      "fits between the arms at t = 0 "
                      "(0.1 m apart), got 0.12"),
            std::string::npos);
  EXPECT_NE(error("  initial_position_m: 0.05", "  initial_position_m: 0.02")
                .find("load.initial_position_m: expected a centre that puts the load between"),
            std::string::npos);
  EXPECT_NE(error("  initial_position_m: 0.05\n",
                  "  initial_position_m: 0.05\nhand:\n  - {on: motor_9, force: {value: 1}}\n")
                .find("hand[0].on: no manipulator with id 'motor_9' (have: motor_1, motor_2; or "
                      "load)"),
            std::string::npos);
  EXPECT_NE(error("  initial_position_m: 0.05\n",
                  "  initial_position_m: 0.05\nhand:\n  - {on: load, force: {value: 1}, from_s: "
                  "2, to_s: 1}\n")
                .find("hand[0].to_s: expected a time after from_s (2 s), got 1"),
            std::string::npos);
  const std::string no_load = text.substr(0, text.find("# A 50 g object"));
  EXPECT_NE(
      teleop::test::scenario_error(no_load + "hand:\n  - {on: load, force: {value: 1}}\n", "g.yaml")
          .find("hand[0].on: no load in this scenario"),
      std::string::npos);
}

TEST(LoadScenario, OnePlantSimulatesEveryArmTheLoadTouches) {
  const scenario::Scenario s = teleop::test::load_shipped("thesis_grasp");
  EXPECT_THROW((void)scenario::plant_config(s, {0}), std::invalid_argument);
  EXPECT_TRUE(scenario::plant_config(s, {0, 1}).load.has_value());
  const record::TraceLayout l = record::make_trace_layout(s);
  for (const char* c : {"x_load", "v_load", "f_load_m", "f_load_s"}) {
    EXPECT_NE(std::find(l.columns.begin(), l.columns.end(), c), l.columns.end()) << c;
  }
}

TEST(ThesisGrasp, EachRfobReadsMinusOnePointFiveNewtonsInSteadyGrasp) {
  // Fig 3-8: "the force -1.5 N because forces are considered as action
  // and reaction". Bar: within 2 % of -1.5 N once the grasp has settled.
  const auto rows = run(teleop::test::load_shipped("thesis_grasp"));
  double worst = 0.0;
  over(rows, 1.0, 3.0, [&](const record::TickRecord& r) {
    for (int i = 0; i < 2; ++i) worst = std::max(worst, std::abs(r.fhat[i] + 1.5));
  });
  std::printf("steady grasp: largest |RFOB + 1.5 N| %.3g N\n", worst);
  EXPECT_LE(worst, 0.02 * 1.5);
  // The load is held where it was, squeezed 0.75 mm on each face.
  EXPECT_NEAR(rows.back().x_load, 0.05, 1e-6);
  EXPECT_NEAR(rows.back().f_load[0], -1.5, 0.03);
}

TEST(ThesisGrasp, InertiaManipulationMovesTheGraspedLoadByTheImpulse) {
  // Fig 3-9: while grasped with 1.5 N the load is moved freely by 1.7 N.
  // Over each 0.1 s push the inertia row's rate changes by ∫F dt / M_v,
  // F = F̂_1 − F̂_2 the force on the row; and the pair with the load obeys
  // Δε̇ = 2 · impulse / (2 M_v + m_L). Bars: both within 5 %.
  const scenario::Scenario s = teleop::test::load_shipped("thesis_grasp_inertia");
  const auto rows = run(s);
  const double mv = s.functions[1].controller.virtual_mass_kg;
  const double ml = s.load->mass_kg;
  const double dt = s.period_s;
  const auto rate = [&](double t) {
    const auto& r = rows[static_cast<std::size_t>(std::llround(t / dt))];
    return r.v[0] - r.v[1];
  };
  for (const auto& [from, to, force] : {std::tuple{0.95, 1.3, 1.7}, std::tuple{1.95, 2.3, -1.7}}) {
    double row_impulse = 0.0;
    over(rows, from, to,
         [&](const record::TickRecord& r) { row_impulse += (r.fhat[0] - r.fhat[1]) * dt; });
    const double change = rate(to) - rate(from);
    const double law = row_impulse / mv;
    const double closed = 2.0 * force * 0.1 / (2.0 * mv + ml);
    std::printf("push %+.1f N: rate change %.5f m/s, law %.5f, closed form %.5f\n", force, change,
                law, closed);
    EXPECT_NEAR(change, law, 0.05 * std::abs(law));
    EXPECT_NEAR(change, closed, 0.05 * std::abs(closed));
  }
  // The second push stops the load; it stays grasped.
  EXPECT_NEAR(rate(2.9), 0.0, 0.005 * std::abs(rate(1.5)));
  // Why the scenario runs at 0.1 ms: at table 3-1's 1 ms the node's DOB
  // compensates only part of the arm's inertia (docs/control.md) and the
  // row moves further than the closed form by more than the 5 % bar.
  const scenario::Scenario at_1ms = scenario::parse_scenario(
      replaced(shipped_text("thesis_grasp_inertia"), "period_s: 0.0001", "period_s: 0.001"),
      "thesis_grasp_inertia.yaml");
  const auto slow = run(at_1ms);
  const auto& before = slow[950];
  const auto& after = slow[1300];
  const double change_1ms = (after.v[0] - after.v[1]) - (before.v[0] - before.v[1]);
  const double closed = 2.0 * 1.7 * 0.1 / (2.0 * mv + ml);
  std::printf(
      "at Ts = 1 ms the same push changes the rate by %.4f m/s (%+.1f %% of the closed form)\n",
      change_1ms, 100.0 * (change_1ms / closed - 1.0));
  EXPECT_GT(change_1ms, 1.05 * closed);
  EXPECT_NEAR(rows.back().fhat[0], -1.5, 0.03);
}

TEST(ThesisSwitching, TheThreeTasksKeepTheirBars) {
  const std::string text = shipped_text("thesis_switching");
  const scenario::Scenario s = scenario::parse_scenario(text, "thesis_switching.yaml");
  const auto rows = run(s);
  // Rigid coupling while the hand pushes the free pair: the distance row
  // stays within 1 % of the distance the pair travels.
  double lo = 1.0, hi = -1.0, worst = 0.0;
  over(rows, 0.0, 10.0, [&](const record::TickRecord& r) {
    lo = std::min(lo, r.x[0]);
    hi = std::max(hi, r.x[0]);
    worst = std::max(worst, std::abs(r.x[0] + r.x[1]));
  });
  std::printf("free: the pair travels %.4f m, distance row within %.3g m\n", hi - lo, worst);
  EXPECT_GT(hi - lo, 0.005);
  EXPECT_LE(worst, 0.01 * (hi - lo));
  // Steady grasp, while placed and while carried: each RFOB within 2 % of −1.5 N.
  double grasp = 0.0;
  const auto steady = [&](const record::TickRecord& r) {
    for (int i = 0; i < 2; ++i) grasp = std::max(grasp, std::abs(r.fhat[i] + 1.5));
  };
  over(rows, 12.0, 20.0, steady);
  over(rows, 25.0, 28.0, steady);
  double impact = 0.0;
  over(rows, 10.0, 11.0,
       [&](const record::TickRecord& r) { impact = std::max(impact, -r.f_load[0]); });
  std::printf("the arms meet the load: contact force peaks at %.1f N\n", impact);
  EXPECT_LT(impact, 20.0);
  std::printf("steady grasp: largest |RFOB + 1.5 N| %.3g N\n", grasp);
  EXPECT_LE(grasp, 0.03);
  EXPECT_EQ(rows[9999].phase, 0);
  EXPECT_EQ(rows[10000].phase, 1);
  EXPECT_EQ(rows[20000].phase, 2);
  // The grasped load was carried by the hand (about 4 cm) and stopped.
  EXPECT_GT(rows.back().x_load - rows[20000].x_load, 0.03);
  // Smooth switching: with the 20 ms blend the largest acceleration step
  // within 50 ms of the switch to grasp is at most 0.2 of that with
  // ramp_s 0. (At 20 s, place and inertia both command nothing of a load
  // at rest: there is no step to smooth.)
  std::string sharp_text = text;
  for (int k = 0; k < 2; ++k)
    sharp_text = replaced(sharp_text, "    ramp_s: 0.02", "    ramp_s: 0");
  const auto sharp = run(scenario::parse_scenario(sharp_text, "thesis_switching.yaml"));
  for (const double at : {10.0}) {
    const double smooth = largest_step_near(rows, at), step = largest_step_near(sharp, at);
    std::printf("switch at %.0f s: largest step %.4f m/s^2 blended, %.4f sharp (ratio %.3f)\n", at,
                smooth, step, smooth / step);
    ASSERT_GT(step, 0.0);
    EXPECT_LE(smooth, 0.2 * step);
  }
}
