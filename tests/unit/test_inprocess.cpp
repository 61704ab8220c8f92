// Scenario regression: every shipped scenario run in process against the
// quality bars of the control core, nominal and perturbed (slave 50 %
// heavier than its nominal mass; Coulomb friction the nodes do not model).
#include <gtest/gtest.h>

#include <cstdio>

#include <cmath>
#include <string>

#include "shipped_scenarios.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/scenario.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/builders.hpp"

namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::load_shipped;

namespace {

record::Metrics run(const scenario::Scenario& s) {
  scenario::validate(s);
  const record::TraceLayout layout = record::make_trace_layout(s);
  record::MetricsAccumulator metrics(s, layout);
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) { metrics.add(r); });
  return metrics.result();
}

enum class Perturbation { none, heavy_slave, unmodelled_coulomb };

const char* name_of(Perturbation p) {
  switch (p) {
    case Perturbation::none: return "nominal";
    case Perturbation::heavy_slave: return "slave 50% heavier than nominal";
    case Perturbation::unmodelled_coulomb: return "unmodelled Coulomb friction";
  }
  return "?";
}

scenario::Scenario perturb(scenario::Scenario s, Perturbation p) {
  for (auto& m : s.manipulators) {
    if (p == Perturbation::heavy_slave && m.role == scenario::Role::slave) {
      m.plant.mass_kg = 1.5 * m.nominal.mass_kg;
    }
    if (p == Perturbation::unmodelled_coulomb) {
      // Dry friction of ~2.5 % of the peak contact force, unknown to the node.
      m.plant.coulomb_friction_N = 0.1;
      m.nominal.coulomb_friction_N = 0.0;
    }
  }
  return s;
}

// The quality bars of the control core (docs/control.md): position error rms
// ≤ 0.5 % of the master's motion; with contact, force error rms and RFOB
// error rms ≤ 5 % of the peak contact force. The force bars do not apply
// with unmodelled friction (the operator then feels it, by design).
void expect_bars(const record::Metrics& m, Perturbation p, const std::string& what) {
  SCOPED_TRACE(what + " / " + name_of(p));
  ASSERT_TRUE(m.finite);
  ASSERT_TRUE(m.position_error_rms_m && m.master_motion_p2p_m);
  EXPECT_GT(*m.master_motion_p2p_m, 0.01);
  EXPECT_LE(*m.position_error_rms_m, 0.005 * *m.master_motion_p2p_m);
  if (p == Perturbation::unmodelled_coulomb) return;
  if (m.contact_fraction && *m.contact_fraction > 0.0) {
    ASSERT_TRUE(m.force_error_rms_N && m.rfob_error_rms_N && m.peak_contact_force_N);
    EXPECT_GT(*m.peak_contact_force_N, 0.5);
    EXPECT_LE(*m.force_error_rms_N, 0.05 * *m.peak_contact_force_N);
    EXPECT_LE(*m.rfob_error_rms_N, 0.05 * *m.peak_contact_force_N);
  }
}

class BilateralScenario : public ::testing::TestWithParam<std::tuple<std::string, Perturbation>> {};

}  // namespace

TEST_P(BilateralScenario, MeetsTheQualityBars) {
  const auto& [name, p] = GetParam();
  const record::Metrics m = run(perturb(load_shipped(name), p));
  expect_bars(m, p, name);
  if (name != "thesis_position_control") {
    ASSERT_TRUE(m.contact_fraction);
    EXPECT_GT(*m.contact_fraction, 0.1) << "the scenario is meant to make contact";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shipped, BilateralScenario,
    ::testing::Combine(::testing::Values("default", "thesis_smc_sim1", "thesis_smc_sim2",
                                         "thesis_force_control", "thesis_position_control"),
                       ::testing::Values(Perturbation::none, Perturbation::heavy_slave,
                                         Perturbation::unmodelled_coulomb)),
    [](const ::testing::TestParamInfo<BilateralScenario::ParamType>& param_info) {
      std::string n = std::get<0>(param_info.param);
      switch (std::get<1>(param_info.param)) {
        case Perturbation::none: return n;
        case Perturbation::heavy_slave: return n + "_heavy_slave";
        case Perturbation::unmodelled_coulomb: return n + "_unmodelled_coulomb";
      }
      return n;
    });

TEST(RigidCoupling, EachArmSettlesWithinOnePercentOfHalfTheCommand) {
  const scenario::Scenario s = load_shipped("thesis_rigid_coupling");
  double worst = 0.0;
  std::uint64_t checked = 0;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    if (r.t_s < 2.0) return;
    ++checked;
    for (int i = 0; i < 2; ++i) worst = std::max(worst, std::abs(r.x[i] - 0.05));
  });
  ASSERT_GT(checked, 1000u);
  EXPECT_LE(worst, 0.01 * 0.05);
}

TEST(InProcess, SameScenarioGivesBitIdenticalRecords) {
  scenario::Scenario s = load_shipped("default");
  s.duration_s = 2.0;
  std::vector<double> a, b;
  process::InProcessOptions o;
  o.ticks = 2000;
  process::run_inprocess(s, o,
                         [&](const record::TickRecord& r) { a.push_back(r.x[1] + r.fhat[0]); });
  process::run_inprocess(s, o,
                         [&](const record::TickRecord& r) { b.push_back(r.x[1] + r.fhat[0]); });
  ASSERT_EQ(a.size(), 2000u);
  EXPECT_EQ(a, b);
}

TEST(InProcess, StopFlagEndsTheRunEarly) {
  scenario::Scenario s = load_shipped("default");
  std::atomic<bool> stop{false};
  process::InProcessOptions o;
  o.stop = &stop;
  std::uint64_t seen = 0;
  const process::InProcessResult r = process::run_inprocess(s, o, [&](const record::TickRecord&) {
    if (++seen == 100) stop = true;
  });
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.ticks, 100u);
}

TEST(ThreeLegged, TranslationTracksItsReferenceAndRotationsStayZero) {
  // Thesis §5.6: eps = x1 + x2 + x3 follows 2 µm sin(t); eps12, eps13 held at 0.
  const scenario::Scenario s = load_shipped("thesis_three_legged");
  double worst_translation = 0.0, worst_rotation = 0.0;
  process::run_inprocess(s, {}, [&](const record::TickRecord& r) {
    if (r.t_s < s.settle_s) return;
    worst_translation = std::max(worst_translation, std::abs(r.eps[0] - 2e-6 * std::sin(r.t_s)));
    worst_rotation = std::max({worst_rotation, std::abs(r.eps[1]), std::abs(r.eps[2])});
  });
  // The SMC tracks a smooth reference with its feed-forward: the error is
  // far below 1 % of the 2 µm amplitude; the rotations see no excitation.
  EXPECT_LT(worst_translation, 0.01 * 2e-6);
  EXPECT_LT(worst_rotation, 1e-12);
}

TEST(ThesisForceControl, Table43GainsConvertedLimitCycleTheForceLoop) {
  // docs/control.md, "Thesis values in SI units": table 4-3's force gains,
  // converted (Kf 453.4, Kd 0.1814) or Kf as printed (100), make the loop
  // limit-cycle at its ±200 bound; the file's Kf 10, Kd 0.04 does not.
  const scenario::Scenario base = load_shipped("thesis_force_control");
  const auto row = [&] {
    for (std::size_t j = 0; j < base.functions.size(); ++j) {
      if (base.functions[j].name == "force_sum") return j;
    }
    return base.functions.size();
  }();
  ASSERT_LT(row, base.functions.size());
  struct Gains {
    double kf, kd, at_least_m;
  };
  for (const Gains g : {Gains{453.4, 0.04, 5e-3}, Gains{100.0, 0.04, 5e-3},
                        Gains{10.0, 0.1814, 1e-3}, Gains{10.0, 0.04, 0.0}}) {
    scenario::Scenario s = base;
    s.functions[row].controller.Kf = g.kf;
    s.functions[row].controller.Kd = g.kd;
    const record::Metrics m = run(s);
    ASSERT_TRUE(m.position_error_rms_m);
    std::printf("force_sum Kf %g, Kd %g: position error rms %.4g mm\n", g.kf, g.kd,
                1e3 * *m.position_error_rms_m);
    if (g.at_least_m > 0.0) {
      EXPECT_GE(*m.position_error_rms_m, g.at_least_m) << g.kf << " " << g.kd;
    } else {
      EXPECT_LE(*m.position_error_rms_m, 1e-5);  // the file's: 7.7 µm
    }
  }
}
