// Unit tests for teleop::record::MetricsAccumulator's contact figures
// (record/src/metrics.cpp): the contact ticks are those where the
// environment pushes (TickRecord::contact, f_env != 0). A tick of
// penetration alone (x > x_e, the one-sided force 0) counts in neither
// contact_fraction nor the force and RFOB errors.
#include "teleop/record/metrics.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "shipped_scenarios.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/trace.hpp"

namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::load_shipped;

namespace {

// A settled bilateral tick of default.yaml (master 0, slave 1) with the
// pair together and the operator balancing the environment.
record::TickRecord settled_tick(std::uint64_t k, double t_s) {
  record::TickRecord r;
  r.tick = k;
  r.t_s = t_s;
  r.x = {0.025, 0.025};
  r.has_operator = true;
  r.has_environment = true;
  r.x_e = 0.02;
  return r;
}

}  // namespace

TEST(Metrics, PenetrationWithoutForceIsNoContactTick) {
  const auto s = load_shipped("default");
  const record::TraceLayout layout = record::make_trace_layout(s);
  ASSERT_TRUE(layout.bilateral);
  record::MetricsAccumulator metrics(s, layout);
  const double t0 = s.settle_s;
  // 1: in contact, pushed with 2 N; the RFOB reads 0.1 N more, the operator
  // balances it.
  record::TickRecord pushed = settled_tick(0, t0);
  pushed.f_env = -2.0;
  pushed.f_op = 2.0;
  pushed.fhat = {2.0, -1.9};
  pushed.contact = true;
  pushed.penetration = true;
  metrics.add(pushed);
  // 2: beyond the surface but leaving it fast: no force. The RFOB still
  // reads −1.5 N and the operator pushes 1 N: counted, these would be
  // errors of 1.5 N and 1 N.
  record::TickRecord leaving = settled_tick(1, t0 + 1e-3);
  leaving.f_env = 0.0;
  leaving.f_op = 1.0;
  leaving.fhat = {1.0, -1.5};
  leaving.contact = false;
  leaving.penetration = true;
  metrics.add(leaving);
  // 3, 4: free.
  for (std::uint64_t k = 2; k < 4; ++k) {
    record::TickRecord free = settled_tick(k, t0 + 1e-3 * static_cast<double>(k));
    free.x_e = 0.03;
    metrics.add(free);
  }
  const record::Metrics m = metrics.result();
  ASSERT_TRUE(m.contact_fraction && m.rfob_error_rms_N && m.force_error_rms_N &&
              m.peak_contact_force_N);
  EXPECT_DOUBLE_EQ(*m.contact_fraction, 0.25);  // one of four settled ticks
  EXPECT_NEAR(*m.rfob_error_rms_N, 0.1, 1e-12);
  EXPECT_NEAR(*m.force_error_rms_N, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(*m.peak_contact_force_N, 2.0);
}

TEST(Metrics, PenetrationAloneGivesNoContactFigures) {
  const auto s = load_shipped("default");
  record::MetricsAccumulator metrics(s, record::make_trace_layout(s));
  record::TickRecord leaving = settled_tick(0, s.settle_s);
  leaving.fhat = {0.0, -1.5};
  leaving.penetration = true;
  metrics.add(leaving);
  const record::Metrics m = metrics.result();
  ASSERT_TRUE(m.contact_fraction);
  EXPECT_EQ(*m.contact_fraction, 0.0);
  EXPECT_FALSE(m.rfob_error_rms_N);
  EXPECT_FALSE(m.force_error_rms_N);
}

TEST(Metrics, ShippedRunsContactIsTheForceAndImpliesPenetration) {
  // default.yaml in process: on every tick contact is f_env != 0 and
  // penetration x_s > x_e; the slave, leaving the surface faster than the
  // spring-damper pushes, gives ticks of penetration alone.
  const auto s = load_shipped("default");
  const record::TraceLayout layout = record::make_trace_layout(s);
  std::uint64_t contact = 0, penetration_only = 0, wrong = 0;
  process::InProcessOptions o;
  o.ticks = 20000;
  process::run_inprocess(s, o, [&](const record::TickRecord& r) {
    const bool beyond = r.x[layout.slave] > r.x_e;
    if (r.contact != (r.f_env != 0.0) || r.penetration != beyond || (r.contact && !beyond)) {
      ++wrong;
    }
    if (r.contact) ++contact;
    if (r.penetration && !r.contact) ++penetration_only;
  });
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(contact, 1000u);
  EXPECT_GT(penetration_only, 0u);
  std::printf("default.yaml, first 20 s: %llu contact ticks, %llu of penetration alone\n",
              static_cast<unsigned long long>(contact),
              static_cast<unsigned long long>(penetration_only));
}
