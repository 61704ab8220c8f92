// The in-process run with a link (docs/control.md, "Delay"): the own-state
// correction is the undelayed run without delay; every fate follows the
// seed; the delays measured are the link's; the bars at 25 ms one
// way with TDPA; what TDPA does where the command is applied as sent; and
// disengaging on a delay spike, with HOLD within max_delay_s + 2 periods
// and a re-engagement without a step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "shipped_scenarios.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/scenario/scenario.hpp"

namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::replaced;
using teleop::test::shipped_text;

namespace {

struct Outcome {
  std::vector<record::TickRecord> rows;
  record::Metrics metrics;
  process::InProcessResult result;
};

Outcome run(const std::string& text, std::uint64_t ticks = 0) {
  const scenario::Scenario s = scenario::parse_scenario(text, "test.yaml");
  Outcome r;
  record::MetricsAccumulator m(s, record::make_trace_layout(s));
  process::InProcessOptions o;
  o.ticks = ticks;
  r.result = process::run_inprocess(s, o, [&](const record::TickRecord& t) {
    r.rows.push_back(t);
    m.add(t);
  });
  r.metrics = m.result();
  return r;
}

// default_delayed.yaml with its link's delay and jitter (10 % of it), the
// compensation and the correction as given; max_delay_s removed unless kept.
std::string delayed(double delay_s, const std::string& compensation, bool correction = true,
                    bool keep_max_delay = false) {
  std::string t = shipped_text("default_delayed");
  t = replaced(t, "  delay_s: 0.025\n", "  delay_s: " + std::to_string(delay_s) + "\n");
  t = replaced(t, "  jitter_s: 0.0025\n", "  jitter_s: " + std::to_string(delay_s / 10) + "\n");
  t = replaced(t, "delay_compensation: tdpa\n", "delay_compensation: " + compensation + "\n");
  if (!correction) t = replaced(t, "  seed: 1\n", "  seed: 1\n  own_state_correction: false\n");
  if (!keep_max_delay) t = replaced(t, "  max_delay_s: 0.1\n", "");
  return t;
}

double min_energy(const Outcome& r) {
  double w = 0.0;
  for (const auto& [id, m] : r.metrics.link["manipulators"].items()) {
    w = std::min(w, m["min_energy_J"].get<double>());
  }
  return w;
}

std::uint64_t safe_ticks(const Outcome& r) {
  std::uint64_t n = 0;
  for (const auto& [id, m] : r.metrics.link["manipulators"].items()) {
    n += m["safe_ticks"].get<std::uint64_t>();
  }
  return n;
}

double largest_position(const Outcome& r) {
  double x = 0.0;
  for (const record::TickRecord& t : r.rows) x = std::max({x, std::abs(t.x[0]), std::abs(t.x[1])});
  return x;
}

// Without delay the node's c + g·z_now is the coordinator's a (to
// rounding): the run is the undelayed one.
TEST(LinkRun, WithoutDelayTheCorrectedCommandIsTheCoordinators) {
  std::string text = shipped_text("default");
  const Outcome plain = run(text, 8000);
  text += "link: {delay_s: 0, jitter_s: 0, loss: 0}\n";
  const Outcome linked = run(text, 8000);
  ASSERT_EQ(plain.rows.size(), linked.rows.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < plain.rows.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      worst = std::max(worst, std::abs(plain.rows[k].x[i] - linked.rows[k].x[i]));
    }
    ASSERT_EQ(linked.rows[k].command_age[1], 0u);
    ASSERT_EQ(linked.rows[k].state_age[1], 0u);
  }
  EXPECT_LT(worst, 1e-9);  // m, over 8 s of 50 mm motion
}

TEST(LinkRun, TheSeedDecidesEveryFate) {
  const std::string a = delayed(0.025, "tdpa");
  const Outcome one = run(a, 3000), two = run(a, 3000);
  const Outcome other = run(replaced(a, "  seed: 1\n", "  seed: 2\n"), 3000);
  bool same = true, differs = false;
  for (std::size_t k = 0; k < one.rows.size(); ++k) {
    same = same && one.rows[k].x[1] == two.rows[k].x[1] &&
           one.rows[k].command_age[1] == two.rows[k].command_age[1];
    differs = differs || one.rows[k].command_age[1] != other.rows[k].command_age[1];
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
}

// The delays measured, against the link's: every arrival's one way within
// one tick of delay_s at the median, the loss at its rate, and what the
// coordinator and the node act on about a delay old.
TEST(LinkRun, MeasuredDelaysAreTheLinks) {
  const Outcome r = run(delayed(0.025, "tdpa"));
  ASSERT_EQ(r.result.link.size(), 1u);
  const auto& c = r.result.link[0];
  EXPECT_EQ(c.manipulator, 1u);
  for (const auto* d : {&c.states, &c.commands}) {
    std::uint64_t arrived = 0, below = 0;
    for (std::uint64_t x : d->arrivals) arrived += x;
    std::size_t median = 0;
    for (; median < d->arrivals.size(); ++median) {
      below += d->arrivals[median];
      if (2 * below >= arrived) break;
    }
    EXPECT_NEAR(static_cast<double>(median), 25.0, 1.0);
    // Every sample sent arrived, was lost, or was still on the way at the end.
    EXPECT_LE(arrived + d->lost, d->sent);
    EXPECT_GE(arrived + d->lost + 25 + 8, d->sent);
    EXPECT_NEAR(static_cast<double>(d->lost) / static_cast<double>(d->sent), 0.01, 0.003);
    EXPECT_EQ(d->delivered + d->late + d->superseded, arrived);
  }
  const auto& ages = r.metrics.link["manipulators"]["s"]["acted_on_age_s"];
  for (const char* who : {"coordinator", "node"}) {
    EXPECT_NEAR(ages[who]["p50"].get<double>(), 0.025, 0.0015) << who;
    EXPECT_LE(ages[who]["max"].get<double>(), 0.025 + 3 * 0.0025 + 0.002) << who;
  }
}

// The link allocates when the run starts (its queues), never per tick: a
// run of 2000 ticks allocates as much as one of 1000.
TEST(LinkRun, NoAllocationPerTick) {
  const scenario::Scenario s = scenario::parse_scenario(delayed(0.025, "tdpa"), "test.yaml");
  const auto ticks = [&](std::uint64_t n) {
    process::InProcessOptions o;
    o.ticks = n;
    return teleop::test::allocations_during(
        [&] { process::run_inprocess(s, o, [](const record::TickRecord&) {}); });
  };
  EXPECT_EQ(ticks(2000), ticks(1000));
}

// The bars at 25 ms one way, 10 % jitter, 1 % loss, with TDPA (docs/control.md, "Delay"): no SAFE,
// inside the workspace, every port's W >= −1 mJ, position error rms <= 10 % of the master's motion.
TEST(LinkRun, TdpaAt25msMeetsTheBars) {
  const Outcome r = run(delayed(0.025, "tdpa", true, true));
  ASSERT_TRUE(r.metrics.finite);
  EXPECT_EQ(safe_ticks(r), 0u);
  EXPECT_LT(largest_position(r), 1.0);  // the workspace walls
  EXPECT_GE(min_energy(r), -1e-3);
  EXPECT_LE(*r.metrics.position_error_rms_m, 0.10 * *r.metrics.master_motion_p2p_m);
  EXPECT_EQ(r.metrics.link["delay_hold_ticks"].get<std::uint64_t>(), 0u);
}

// Applied as sent, the slave's own loop goes round the link: without TDPA
// it oscillates and the network generates energy; TDPA keeps every port's
// observed energy at or above zero and the pair together.
TEST(LinkRun, AsSentTdpaKeepsWhatNoneLoses) {
  const Outcome none = run(delayed(0.025, "none", false));
  const Outcome tdpa = run(delayed(0.025, "tdpa", false));
  EXPECT_GT(none.metrics.link["energy_generated_J"].get<double>(), 1.0);
  EXPECT_GT(*none.metrics.position_error_rms_m, 0.10 * *none.metrics.master_motion_p2p_m);
  EXPECT_GE(min_energy(tdpa), -1e-3);
  EXPECT_LE(tdpa.metrics.link["energy_generated_J"].get<double>(), 1e-3);
  EXPECT_LE(*tdpa.metrics.position_error_rms_m, 0.10 * *tdpa.metrics.master_motion_p2p_m);
  EXPECT_EQ(safe_ticks(tdpa), 0u);
}

// A 300 ms spike from 10 s for 0.5 s: the coordinator's guard HOLDs within
// max_delay_s + 2 periods, and once the delay is back the system
// re-engages after reengage_after_s without a step in the drives' currents.
TEST(LinkRun, ADelaySpikeHoldsAndReengagesWithoutAStep) {
  std::string t = delayed(0.025, "tdpa", true, true);
  t = replaced(t, "  seed: 1\n", "  seed: 1\n  spikes: [{at_s: 10.0, for_s: 0.5, delay_s: 0.3}]\n");
  const Outcome r = run(t, 14000);
  const double period = 0.001, max_delay = 0.1, reengage = 0.2;
  std::size_t held = 0, back = 0;
  for (std::size_t k = 1; k < r.rows.size(); ++k) {
    if (r.rows[k].delay_hold && !r.rows[k - 1].delay_hold && held == 0) held = k;
    if (!r.rows[k].delay_hold && r.rows[k - 1].delay_hold) back = k;
  }
  ASSERT_GT(held, 0u);
  ASSERT_GT(back, held);
  EXPECT_GE(r.rows[held].t_s, 10.0);
  EXPECT_LE(r.rows[held].t_s, 10.0 + max_delay + 2 * period);
  // The last slow sample was sent just before 10.5 s; the fast ones after
  // arrive from 10.5 s + 25 ms ± jitter; then reengage_after_s.
  EXPECT_GE(r.rows[back].t_s, 10.5 + reengage);
  EXPECT_LE(r.rows[back].t_s, 10.5 + 0.025 + 3 * 0.0025 + reengage + 2 * period);
  EXPECT_EQ(r.metrics.link["delay_hold_episodes"].get<std::uint64_t>(), 1u);
  // No step: the largest change of either drive's current per tick in the
  // 0.3 s after re-engaging is within what the run had before the spike.
  double before = 0.0, after = 0.0;
  for (std::size_t k = 3001; k < r.rows.size(); ++k) {
    const double step = std::max(std::abs(r.rows[k].current[0] - r.rows[k - 1].current[0]),
                                 std::abs(r.rows[k].current[1] - r.rows[k - 1].current[1]));
    if (r.rows[k].t_s < 10.0) before = std::max(before, step);
    if (k >= back && k < back + 300) after = std::max(after, step);
  }
  EXPECT_LE(after, before);
  EXPECT_EQ(safe_ticks(r), 0u);
}

}  // namespace
