// Operator requests (teleop_ctl): their text checked against the scenario,
// the coordinator applying them at their tick, and events.jsonl replay.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <variant>

#include "alloc_counter.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/control/coordinator.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/requests.hpp"

namespace control = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
using control::OperatorRequest;
using control::Vec;

namespace {

std::string rejection(const scenario::Scenario& s, const std::string& text) {
  const auto r = scenario::parse_request(s, text);
  const auto* why = std::get_if<std::string>(&r);
  return why ? *why : "";
}

OperatorRequest accepted(const scenario::Scenario& s, const std::string& text) {
  const auto r = scenario::parse_request(s, text);
  EXPECT_TRUE(std::holds_alternative<OperatorRequest>(r)) << text << ": " << rejection(s, text);
  return std::holds_alternative<OperatorRequest>(r) ? std::get<OperatorRequest>(r)
                                                    : OperatorRequest{};
}

Vec vec(double a, double b) {
  Vec v(2);
  v << a, b;
  return v;
}

}  // namespace

TEST(RequestText, NamesWhatItChangesOrSaysWhyNot) {
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  EXPECT_EQ(accepted(s, "phase released").phase, 2u);
  EXPECT_EQ(accepted(s, "clutch on").kind, OperatorRequest::Kind::clutch_on);
  EXPECT_EQ(accepted(s, "clutch off").kind, OperatorRequest::Kind::clutch_off);
  const OperatorRequest set = accepted(s, "set position_difference.C 25");
  EXPECT_EQ(set.function, 0u);
  EXPECT_EQ(set.key, &control::ControllerConfig::C);
  EXPECT_EQ(set.value, 25.0);
  EXPECT_EQ(accepted(s, "set force_sum.reference 0.5").key, nullptr);
  EXPECT_EQ(rejection(s, "phase nowhere"),
            "no phase 'nowhere' (have: engaged, clutch, released, clutch_2, released_2)");
  EXPECT_EQ(
      rejection(s, "set position_difference.Kf 2"),
      "position_difference has no key 'Kf' (can set: reference, coefficients[i], C, D, limit)");
  EXPECT_EQ(rejection(s, "set nothing.C 2"), "no function 'nothing'");
  EXPECT_EQ(rejection(s, "set position_difference.C x"), "expected a finite number, got 'x'");
  EXPECT_EQ(rejection(s, "set position_difference.C inf"), "expected a finite number, got 'inf'");
  EXPECT_NE(rejection(s, "set position_difference.C -1")
                .find("value out of bounds: "
                      "functions[0].controller.C: "
                      "expected a number > 0, got -1"),
            std::string::npos);
  EXPECT_NE(rejection(s, "jump").find("expected 'phase NAME', 'clutch on|off'"), std::string::npos);
  const scenario::Scenario d = teleop::test::load_shipped("default");
  EXPECT_EQ(rejection(d, "clutch on"), "the scenario has no phase named 'clutch' (have: none)");
  const scenario::Scenario v = teleop::test::load_shipped("thesis_smc_sim1");
  for (const auto& f : v.functions) {
    if (f.reference.type != control::SignalType::constant) {
      EXPECT_EQ(rejection(v, "set " + f.name + ".reference 1"),
                "only a constant reference can be set (" + f.name + "'s is not)");
    }
  }
  // A motor angle whose reference is a tip path's inverse kinematics.
  const scenario::Scenario c = teleop::test::load_shipped("thesis_pantograph_classical");
  EXPECT_EQ(rejection(c, "set theta1.reference 1"),
            "theta1's reference is a tip path (tip_reference): it cannot be set");
}

TEST(RequestApplied, PhaseRequestSwitchesOnItsTickAndStopsTheTimedPhases) {
  const scenario::Scenario s = teleop::test::load_shipped("switching");
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  control::CoordinatorOutput out = c.make_output();
  const Vec z = vec(0, 0);
  ASSERT_TRUE(c.schedule(accepted(s, "phase fixture"), 100));
  for (int k = 0; k < 12000; ++k) {
    ASSERT_TRUE(c.step(1e-3 * k, z, z, z, out));
    EXPECT_EQ(out.phase, k < 100 ? 0 : 2) << k;  // heavy (at_s 9) never comes
    EXPECT_EQ(out.switched, k == 100) << k;
  }
  EXPECT_TRUE(c.manual());
}

TEST(RequestApplied, ClutchGoesBackToThePhaseItLeftKeepingTheOffset) {
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  control::CoordinatorOutput out = c.make_output();
  const Vec z = vec(0, 0);
  ASSERT_TRUE(c.schedule(accepted(s, "clutch on"), 10));
  ASSERT_TRUE(c.schedule(accepted(s, "clutch off"), 20));
  for (int k = 0; k < 60; ++k) {
    // The master moved 2 cm while clutched.
    const Vec x = k < 15 ? z : vec(0.02, 0.0);
    ASSERT_TRUE(c.step(1e-3 * k, x, z, z, out));
    EXPECT_EQ(out.phase, k >= 10 && k < 20 ? 1 : 0) << k;
    if (k >= 20) {
      // position_difference re-engaged at the new offset: no error, no pull.
      EXPECT_EQ(out.sigma(0), 0.0) << k;
      EXPECT_FALSE(out.reengaging) << k;
    }
  }
  EXPECT_FALSE(c.clutched());
}

TEST(RequestApplied, SetRampsOverThePhasesRampTicks) {
  // clutch.yaml's phases blend over the default 20 ms: C goes from 40 to
  // 60 in 20 equal steps, the first on the request's tick.
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  control::CoordinatorOutput out = c.make_output();
  const Vec z = vec(0, 0);
  ASSERT_TRUE(c.schedule(accepted(s, "set position_difference.C 60"), 5));
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE(c.step(1e-3 * k, z, z, z, out));
    const double expected = k < 5 ? 40.0 : (k >= 24 ? 60.0 : 40.0 + (k - 4) * 1.0);
    EXPECT_NEAR(c.functions()[0].controller.C, expected, 1e-12) << k;
  }
  EXPECT_EQ(c.functions()[0].controller.C, 60.0);  // exactly the target at the end
}

TEST(RequestApplied, TooManyWaitingIsRefused) {
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  const OperatorRequest r = accepted(s, "set force_sum.Kf 4");
  for (std::size_t k = 0; k < control::FunctionCoordinator::kMaxScheduled; ++k) {
    EXPECT_TRUE(c.schedule(r, 100 + k));
  }
  EXPECT_FALSE(c.can_schedule());
  EXPECT_FALSE(c.schedule(r, 200));
}

TEST(RequestEvents, ReadsTheRequestLinesAndNamesABadOne) {
  const auto path = std::filesystem::temp_directory_path() / "teleop_test_events.jsonl";
  std::ofstream(path) << R"({"event":"phase","phase":"a","tick":0})"
                      << "\n"
                      << R"({"event":"request","request":"clutch on","t_s":1.5,"tick":1500})"
                      << "\n\n"
                      << R"({"event":"request","request":"clutch off","tick":2500})"
                      << "\n";
  const auto got = record::read_request_events(path);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].tick, 1500u);
  EXPECT_EQ(got[0].text, "clutch on");
  EXPECT_EQ(got[1].tick, 2500u);
  std::ofstream(path) << R"({"event":"request","tick":-3,"request":"x"})"
                      << "\n";
  try {
    (void)record::read_request_events(path);
    ADD_FAILURE() << "a negative tick was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("teleop_test_events.jsonl:1: a request event needs"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(RequestApplied, ACoefficientRebuildsEveryTItIsInWithoutAJump) {
  // scaled_micro.yaml: position scale 0.1 in [0.1, -1]; the operator makes
  // it 0.2. T and T⁻¹ are rebuilt in place (T·T⁻¹ = I), and the position
  // row re-engages from where it is: no error step.
  const scenario::Scenario s = teleop::test::load_shipped("scaled_micro");
  const std::string row = s.functions[0].name;
  // [1, 10] and [0.1, 1] are dependent.
  EXPECT_NE(rejection(s, "set " + row + ".coefficients[1] 1")
                .find("would leave a T without full rank: functions:"),
            std::string::npos)
      << rejection(s, "set " + row + ".coefficients[1] 1");
  EXPECT_EQ(rejection(s, "set " + row + ".coefficients[2] 1"),
            "no coefficients[2] (" + row + " has 2)");
  const OperatorRequest r = accepted(s, "set " + row + ".coefficients[0] 0.2");
  EXPECT_EQ(r.kind, OperatorRequest::Kind::coefficient);
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  control::CoordinatorOutput out = c.make_output();
  ASSERT_TRUE(c.schedule(r, 3));
  const Vec x = vec(0.05, 0.005), z = vec(0, 0);
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(c.step(1e-3 * k, x, z, z, out));
    EXPECT_NEAR(out.eps(0), (k < 3 ? 0.1 : 0.2) * 0.05 - 0.005, 1e-15) << k;
    if (k == 3) {
      // Zero error from where it is; only the reference's return rate shows
      // (instead of C · 0.005 without the re-engagement).
      EXPECT_NEAR(out.sigma(0), -s.safety.reengage_rate_m_per_s, 1e-12);
    }
  }
  EXPECT_EQ(c.space().T(0, 0), 0.2);
  EXPECT_TRUE((c.space().T * c.space().T_inv).isIdentity(1e-12));
}

TEST(RequestApplied, PhasedStepsWithEveryKindOfRequestAllocateNothing) {
  // The tick path of a phased coordinator (clutch.yaml) through a clutch,
  // a retune ramp, a coefficient change with its T⁻¹ rebuild, the clutch's
  // release and a phase request: no allocation, once the requests are parsed
  // (parsing happens off the tick path, on the receive thread).
  const scenario::Scenario s = teleop::test::load_shipped("clutch");
  const std::array<std::pair<std::uint64_t, OperatorRequest>, 5> requests = {{
      {10, accepted(s, "clutch on")},
      {30, accepted(s, "set position_difference.C 60")},
      {50, accepted(s, "set position_difference.coefficients[0] 1.5")},
      {70, accepted(s, "clutch off")},
      {90, accepted(s, "phase released")},
  }};
  control::FunctionCoordinator c = scenario::make_coordinator(s);
  control::CoordinatorOutput out = c.make_output();
  const Vec x = vec(0.01, 0.002), v = vec(0.05, 0.04), f = vec(0.5, -0.4);
  int switches = 0;
  const long n = teleop::test::allocations_during([&] {
    std::size_t next = 0;
    for (std::uint64_t k = 0; k < 200; ++k) {
      for (; next < requests.size() && requests[next].first == k; ++next) {
        (void)c.schedule(requests[next].second, k);
      }
      (void)c.step(1e-3 * static_cast<double>(k), x, v, f, out);
      switches += out.switched ? 1 : 0;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(switches, 3);  // clutch, back, released
  EXPECT_EQ(c.space().T(0, 0), 1.5);
}
