// A node with a polled drive (process/drive_site.hpp, local_drive.hpp): the
// local drive wired by hand with the coordinator's loop in lockstep
// reproduces the in-process run bit for bit; a drive fault brakes the drive
// for the rest of the run and stops the node's states; a realtime tick the
// node's machine slept through holds the last command; and the local drive
// is refused where the plant couples the sites.
#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "shipped_scenarios.hpp"
#include "teleop/process/coordinator_loop.hpp"
#include "teleop/process/drive_site.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/process/local_drive.hpp"

namespace msg = teleop::msg;
namespace scenario = teleop::scenario;
namespace drive = teleop::drive;
using teleop::process::CoordinatorLoop;
using teleop::process::DriveSite;
using teleop::process::EventKind;
using teleop::process::LocalDrive;
using teleop::test::load_shipped;

namespace {

// The two sites' nodes on local drives and the coordinator, in lockstep, as
// the DDS adapters pass the samples: the trace's doubles of run_inprocess.
void expect_inprocess_run(const std::string& name, std::uint64_t max_ticks) {
  const scenario::Scenario s = load_shipped(name);
  const std::uint64_t ticks = std::min<std::uint64_t>(s.ticks(), max_ticks);
  const std::size_t n = s.manipulators.size();
  std::vector<teleop::record::TickRecord> expected;
  teleop::process::InProcessOptions o;
  o.ticks = ticks;
  (void)teleop::process::run_inprocess(
      s, o, [&](const teleop::record::TickRecord& r) { expected.push_back(r); });

  std::vector<std::unique_ptr<LocalDrive>> drives;
  std::vector<std::unique_ptr<DriveSite>> sites;
  for (std::size_t i = 0; i < n; ++i) {
    drives.push_back(std::make_unique<LocalDrive>(s, i));
    sites.push_back(std::make_unique<DriveSite>(s, i, ticks, true, *drives[i], drives[i].get()));
  }
  CoordinatorLoop coord(s, ticks, true, 0);
  for (std::uint64_t k = 0; k < ticks; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const DriveSite::Out st = sites[i]->begin_tick(k, 0);
      ASSERT_TRUE(st.state);
      ASSERT_FALSE(st.truth);
      ASSERT_TRUE(coord.on_state(*st.state, 0));
    }
    const CoordinatorLoop::Out& out = coord.serve(0);
    ASSERT_EQ(out.command_count, n);
    const msg::FunctionStatus status = out.statuses[0];
    const teleop::record::TickRecord& r = expected[k];
    for (std::size_t c = 0; c < n; ++c) {
      const msg::AccelerationCommand cmd = out.commands[c];
      const DriveSite::Out act = sites[cmd.manipulator]->on_command(cmd, 0);
      ASSERT_TRUE(act.truth);
      ASSERT_TRUE(sites[cmd.manipulator]->tick_done());
      const msg::PlantTruth& t = *act.truth;
      const std::size_t i = cmd.manipulator;
      ASSERT_EQ(t.tick, k);
      ASSERT_EQ(t.position_m, r.x[i]) << name << " tick " << k;
      ASSERT_EQ(t.velocity_m_s, r.v[i]) << name << " tick " << k;
      ASSERT_EQ(t.current_A, r.current[i]) << name << " tick " << k;
      ASSERT_EQ(t.fhat_ext_N, r.fhat[i]) << name << " tick " << k;
      if (t.has_environment) {
        ASSERT_EQ(t.f_env_N, r.f_env) << name << " tick " << k;
      }
      ASSERT_EQ(status.eps[i], r.eps[i]) << name << " tick " << k;
    }
  }
  for (const auto& site : sites) EXPECT_TRUE(site->finished());
}

// A drive for the tests: a unit mass under the current (K_t = 1), with a
// fault from a chosen read on; it records what it was told.
class ScriptedDrive final : public drive::Drive {
 public:
  void start() override {}
  drive::Reading read() noexcept override {
    ++reads;
    return {.position_m = x, .applied_current_A = i, .faults = reads > fault_from ? fault : 0u};
  }
  void write(const drive::Command& c) noexcept override {
    writes.push_back(c);
    i = c.mode == drive::Mode::active ? c.current_A : 0.0;
  }
  void stop() noexcept override { stopped = true; }

  double x = 0.0, i = 0.0;
  std::uint64_t reads = 0;
  std::uint64_t fault_from = std::numeric_limits<std::uint64_t>::max();
  std::uint32_t fault = drive::fault_overcurrent;
  std::vector<drive::Command> writes;
  bool stopped = false;
};

msg::AccelerationCommand command(std::size_t m, std::uint64_t tick, double a) {
  return teleop::process::command_sample(m, tick, a, false, 0, 0, 0);
}

}  // namespace

TEST(DriveSite, LocalDrivesWiredInLockstepReproduceTheInProcessRunBitForBit) {
  expect_inprocess_run("default", 3000);  // through the first contacts (from about 1.2 s)
  expect_inprocess_run("thesis_force_control", 400);
  expect_inprocess_run("clutch", 1500);
}

TEST(DriveSite, WithAnInnerLoopLocalDrivesReproduceTheInProcessRunBitForBit) {
  // Ten inner steps per tick (inner_period_s 0.1 ms): the drives are read
  // and written every inner period, the coordinator ticks every tenth.
  const scenario::Scenario s = load_shipped("bilateral_inner_loop");
  ASSERT_EQ(s.inner_steps(), 10);
  expect_inprocess_run("bilateral_inner_loop", 2500);
}

TEST(DriveSite, ADriveFaultBrakesForTheRestOfTheRunAndStopsTheStates) {
  const scenario::Scenario s = load_shipped("default");
  ScriptedDrive d;
  d.fault_from = 3;  // the 4th reading reports an overcurrent
  DriveSite site(s, 1, 10, false, d, nullptr);
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(site.begin_tick(k, 0).state) << k;
    const DriveSite::Out out = site.on_command(command(1, k, 0.5), 1000);
    ASSERT_TRUE(out.truth);
    EXPECT_EQ(d.writes.back().mode, drive::Mode::active);
  }
  for (std::uint64_t k = 3; k < 6; ++k) {
    const DriveSite::Out out = site.begin_tick(k, 0);
    EXPECT_FALSE(out.state) << k;
    ASSERT_TRUE(out.truth);
    EXPECT_EQ(out.truth->current_A, 0.0);
    EXPECT_TRUE(site.tick_done());
    EXPECT_EQ(d.writes.back().mode, drive::Mode::brake) << k;
  }
  EXPECT_EQ(d.reads, 4u);  // a faulted drive is not read again
  EXPECT_TRUE(site.faulted());
  EXPECT_EQ(site.faults(), drive::fault_overcurrent);
  EXPECT_EQ(site.stats().fault_ticks, 3u);
  EXPECT_EQ(site.node().events().count(EventKind::drive_fault), 1u);
}

TEST(DriveSite, AHardwareDrivesTruthIsWhatTheNodeMeasured) {
  const scenario::Scenario s = load_shipped("default");
  ScriptedDrive d;
  d.x = 0.0;  // where the scenario starts it (the node's observers start there)
  DriveSite site(s, 0, 10, true, d, nullptr);
  ASSERT_TRUE(site.begin_tick(0, 0).state);
  const DriveSite::Out out = site.on_command(command(0, 0, 2.0), 0);
  ASSERT_TRUE(out.truth);
  EXPECT_EQ(out.truth->position_m, d.x);
  d.x = 1e-5;  // the encoder moved: the next truth is the new reading
  ASSERT_TRUE(site.begin_tick(1, 0).state);
  const DriveSite::Out next = site.on_command(command(0, 1, 2.0), 0);
  ASSERT_TRUE(next.truth);
  EXPECT_EQ(next.truth->position_m, 1e-5);
  EXPECT_GT(next.truth->velocity_m_s, 0.0);  // the node's estimate
  // a = 2 m/s² on the nominal 0.2 kg with K_t = 1 N/A: 0.4 A, plus what the
  // DOB adds (nothing at its first tick).
  ASSERT_EQ(d.writes.size(), 2u);
  EXPECT_NEAR(d.writes[0].current_A, 0.4, 1e-12);
  EXPECT_EQ(out.truth->current_A, d.writes[0].current_A);
  EXPECT_EQ(out.truth->external_force_N, 0.0);  // not measured
}

TEST(DriveSite, ATickTheMachineSleptThroughHoldsTheLastCommand) {
  const scenario::Scenario s = load_shipped("default");
  ScriptedDrive d;
  DriveSite site(s, 1, 10, false, d, nullptr);
  ASSERT_TRUE(site.begin_tick(0, 0).state);
  ASSERT_TRUE(site.on_command(command(1, 0, 1.0), 1000).truth);
  const drive::Command held = d.writes.back();
  const DriveSite::Out out = site.skip(1, 1'000'000);
  ASSERT_TRUE(out.truth);
  EXPECT_EQ(d.writes.back().current_A, held.current_A);
  EXPECT_EQ(d.writes.back().mode, drive::Mode::active);
  EXPECT_EQ(d.reads, 1u);
  EXPECT_EQ(site.stats().skipped_ticks, 1u);
  EXPECT_EQ(site.stats().missed_ticks, 1u);
  // The next tick is observed two ticks after the last.
  ASSERT_TRUE(site.begin_tick(2, 0).state);
}

// Realtime across a link (default_delayed.yaml's slave): the node acts on
// its sensor sample at once, so the tick's truth and the drive's write come
// with the state, and nothing waits for a command.
TEST(DriveSite, RealtimeAcrossTheLinkActsWithTheSensorSample) {
  const scenario::Scenario s = load_shipped("default_delayed");
  ScriptedDrive d;
  DriveSite site(s, 1, 10, false, d, nullptr);
  for (std::uint64_t k = 0; k < 3; ++k) {
    const DriveSite::Out out = site.begin_tick(k, static_cast<std::int64_t>(k) * 1'000'000);
    ASSERT_TRUE(out.state);
    ASSERT_TRUE(out.truth);
    EXPECT_EQ(out.truth->tick, k);
    EXPECT_FALSE(out.earlier);  // no tick left waiting
    EXPECT_EQ(d.writes.size(), k + 1);
  }
  EXPECT_EQ(site.stats().missed_ticks, 0u);
}

TEST(DriveSite, ACommandThatNeverCameIsReplacedAtTheNextReleaseAtTheLatest) {
  const scenario::Scenario s = load_shipped("default");
  ScriptedDrive d;
  DriveSite site(s, 1, 10, false, d, nullptr);
  ASSERT_TRUE(site.begin_tick(0, 0).state);
  ASSERT_TRUE(site.on_command(command(1, 0, 1.0), 100).truth);
  ASSERT_TRUE(site.begin_tick(1, 1'000'000).state);
  // No command for tick 1: the release of tick 2 acts on the newest first.
  const DriveSite::Out out = site.begin_tick(2, 2'000'000);
  ASSERT_TRUE(out.earlier);
  EXPECT_EQ(out.earlier->tick, 1u);
  EXPECT_DOUBLE_EQ(out.earlier->latency_us, 1000.0);  // release of tick 1 → written
  EXPECT_FALSE(out.truth);
  ASSERT_TRUE(out.state);
  EXPECT_EQ(out.state->tick, 2u);
  EXPECT_EQ(d.writes.size(), 2u);
  EXPECT_EQ(site.stats().missed_ticks, 1u);  // written a period after its release
  // A tick skipped while the one before still waits: that one's truth comes first.
  const DriveSite::Out skipped = site.skip(3, 3'000'000);
  ASSERT_TRUE(skipped.earlier);
  EXPECT_EQ(skipped.earlier->tick, 2u);
  ASSERT_TRUE(skipped.truth);
  EXPECT_EQ(skipped.truth->tick, 3u);
  EXPECT_EQ(d.writes.size(), 4u);  // ticks 0, 1, 2 and the held command over 3
}

TEST(LocalDrive, IsRefusedWhereThePlantCouplesTheSites) {
  for (const char* name :
       {"thesis_grasp", "pantograph_bilateral", "thesis_three_legged_robot_dob"}) {
    const scenario::Scenario s = load_shipped(name);
    EXPECT_FALSE(scenario::local_drive_refusal(s, 0).empty()) << name;
    EXPECT_THROW(LocalDrive(s, 0), std::invalid_argument) << name;
  }
  const scenario::Scenario s = load_shipped("default");
  EXPECT_EQ(scenario::local_drive_refusal(s, 0), "");
  EXPECT_EQ(scenario::local_drive_refusal(s, 1), "");
}

TEST(LocalDrive, BrakesAndCoastsAsPlantSimDoes) {
  scenario::Scenario s = load_shipped("default");
  LocalDrive d(s, 1);
  d.write({.current_A = 1.0, .mode = drive::Mode::active});
  EXPECT_EQ(d.read().applied_current_A, 1.0);
  d.write({.current_A = 1.0, .mode = drive::Mode::brake});
  EXPECT_EQ(d.read().applied_current_A, 0.0);
  EXPECT_TRUE(d.braking());
  d.write({.current_A = 1.0, .mode = drive::Mode::off});
  EXPECT_EQ(d.read().applied_current_A, 0.0);
  EXPECT_FALSE(d.braking());
  EXPECT_EQ(d.periods(), 3u);
}

TEST(DriveSite, ACommunicationFaultIsALostSampleUpToSafeAfterS) {
  const scenario::Scenario s = load_shipped("default");  // safe_after_s 0.05 s: 50 ticks
  ScriptedDrive d;
  d.fault_from = 1;
  d.fault = drive::fault_communication;
  DriveSite site(s, 1, 100, false, d, nullptr);
  ASSERT_TRUE(site.begin_tick(0, 0).state);
  ASSERT_TRUE(site.on_command(command(1, 0, 1.0), 100).truth);
  const drive::Command held = d.writes.back();
  for (std::uint64_t k = 1; k <= 50; ++k) {
    const DriveSite::Out out = site.begin_tick(k, 0);
    EXPECT_FALSE(out.state) << k;
    EXPECT_TRUE(site.tick_done());
    EXPECT_EQ(d.writes.back().current_A, held.current_A) << k;
    EXPECT_EQ(d.writes.back().mode, drive::Mode::active) << k;
  }
  EXPECT_FALSE(site.faulted());
  EXPECT_EQ(site.stats().comm_fault_ticks, 50u);
  (void)site.begin_tick(51, 0);  // the 51st in a row latches
  EXPECT_TRUE(site.faulted());
  EXPECT_EQ(d.writes.back().mode, drive::Mode::brake);
}

TEST(DriveSite, RealtimeInnerStepsDoNotWaitForTheCommand) {
  const scenario::Scenario s = load_shipped("bilateral_inner_loop");  // N = 10
  ScriptedDrive d;
  DriveSite site(s, 1, 10, false, d, nullptr);
  ASSERT_TRUE(site.begin_tick(0, 0).state);
  ASSERT_TRUE(site.on_command(command(1, 0, 1.0), 50'000).truth);
  for (int m = 1; m < 10; ++m) (void)site.inner(0, m, 100'000 * m);
  EXPECT_EQ(d.writes.size(), 10u);  // one write per inner period
  EXPECT_EQ(d.reads, 10u);
  // Tick 1's command is late: the first inner release acts on the newest
  // (tick 0's) first, then steps on.
  ASSERT_TRUE(site.begin_tick(1, 1'000'000).state);
  const DriveSite::Out late = site.inner(1, 1, 1'100'000);
  ASSERT_TRUE(late.truth);
  EXPECT_EQ(late.truth->tick, 1u);
  EXPECT_EQ(late.truth->command_tick, 0u);  // acted on tick 0's command
  EXPECT_EQ(d.writes.size(), 12u);          // the tick's actuation and inner step 1
  // The command that comes now acts from the next inner step: no extra write.
  EXPECT_FALSE(site.on_command(command(1, 1, -1.0), 1'150'000).truth);
  EXPECT_EQ(d.writes.size(), 12u);
  const double before = d.writes.back().current_A;
  (void)site.inner(1, 2, 1'200'000);
  EXPECT_EQ(d.writes.size(), 13u);
  EXPECT_LT(d.writes.back().current_A, before);  // −1 m/s² now held instead of +1
  EXPECT_EQ(site.node().stats().no_fresh_command, 1u);
}
