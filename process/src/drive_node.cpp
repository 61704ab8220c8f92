// A node with a polled drive (`local` or a registered hardware drive): the
// node owns its site's tick clock (DriveSite), talks to the coordinator over
// DDS and records its manipulator's truth, with no plant_sim.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "teleop/launch/cli.hpp"
#include "teleop/process/drive_site.hpp"
#include "teleop/process/local_drive.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/plant_loop.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/process/service.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/record/recording_queue.hpp"

namespace teleop::process {

namespace {

// The DDS side: the commands of this manipulator (its partition), the state
// to the coordinator and the truth to the recorder (the system's).
struct DriveNodeIo {
  DriveNodeIo(Context& ctx, std::size_t manipulator)
      : topics(ctx),
        mine_in(ctx.subscriber_for({manipulator})),
        accel_in(mine_in, topics.accel),
        state_out(ctx.publisher, topics.state),
        truth_out(ctx.publisher, topics.plant_truth) {}

  bool matched(bool recorder) const {
    return accel_in.matched().current_count >= 1 && state_out.matched().current_count >= 1 &&
           (!recorder || truth_out.matched().current_count >= 1);
  }

  Topics topics;
  transport::Subscriber mine_in;
  transport::Reader<msg::AccelerationCommand> accel_in;
  transport::Writer<msg::ManipulatorState> state_out;
  transport::Writer<msg::PlantTruth> truth_out;
};

// Waits until the coordinator (and the recorder) are ready and matched.
StartupResult wait_for_site(Context& ctx, Peers& peers, const DriveNodeIo& io) {
  const bool recorder = ctx.options.expect_recorder;
  return wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return io.matched(recorder) && peers.count(Role::coordinator, PeerState::ready) >= 1 &&
               (!recorder || peers.count(Role::recorder, PeerState::ready) >= 1);
      },
      [&] {
        return fmt::format(
            "the function coordinator{} (command writers {}, state readers {}{}); is every "
            "process started with the same --domain, --system-id and --mode?",
            recorder ? " and the recorder" : "", io.accel_in.matched().current_count,
            io.state_out.matched().current_count,
            recorder ? fmt::format(", truth readers {}", io.truth_out.matched().current_count)
                     : std::string());
      });
}

// The per-sample work (commands, on the DDS receive thread under LoopSync's
// lock) and the writes of what the DriveSite returns. In lockstep the next
// tick begins as soon as this one is actuated.
class DriveNodeService {
 public:
  DriveNodeService(Context& ctx, DriveNodeIo& io, DriveSite& site, LoopSync& sync, RunWatch& watch,
                   TruthStream& truths)
      : ctx_(ctx),
        io_(io),
        site_(site),
        sync_(sync),
        watch_(watch),
        truths_(truths),
        lockstep_(ctx.options.mode == Mode::lockstep) {}

  void operator()() {
    msg::AccelerationCommand cmd{};
    transport::SampleInfo info;
    while (io_.accel_in.take(cmd, info) > 0) {
      if (info.valid_data) write(site_.on_command(cmd, monotonic_ns()));
    }
    if (!lockstep_ || !site_.tick_done() || done_) return;
    if (site_.tick() + 1 < ctx_.ticks) {
      write(site_.begin_tick(site_.tick() + 1, monotonic_ns()));
    } else {
      done_ = true;
      wall_end_ns_ = monotonic_ns();
      sync_.wake();
    }
  }

  void write(const DriveSite::Out& out) {
    if (out.earlier) truths_.push(*out.earlier);
    if (out.truth) truths_.push(*out.truth);
    if (out.state) {
      write_stamped(ctx_, io_.state_out, *out.state, StreamId::state, site_.node().events());
    }
    if (out.any()) watch_.progress();
  }

  bool done() const noexcept { return done_; }
  std::int64_t wall_end_ns() const noexcept { return wall_end_ns_; }

 private:
  Context& ctx_;
  DriveNodeIo& io_;
  DriveSite& site_;
  LoopSync& sync_;
  RunWatch& watch_;
  TruthStream& truths_;
  bool lockstep_;
  bool done_ = false;
  std::int64_t wall_end_ns_ = 0;
};

int run_lockstep(Context& ctx, DriveSite& site, DriveNodeService& service, RunWatch& watch,
                 LoopSync& sync, LoopSync::Lock& lk) {
  EventLogger events(ctx, site.node().events());
  service.write(site.begin_tick(0, monotonic_ns()));
  service();  // what arrived before the listener was installed
  const MainLoopHooks hooks{.finished = [&] { return service.done(); },
                            .tick = [&] { return site.tick(); },
                            .started = [] { return true; },
                            .waiting_for = [] { return std::string("an acceleration command"); },
                            .timed = nullptr,
                            .period_ns = 0};
  return run_main_loop(ctx, watch, sync, lk, events, site.node().rejected(), hooks);
}

// Realtime: tick k is released at t0 + k·period on this node's clock; a
// command that has not come 0.6 periods after the release is replaced by
// the newest one held (NodeLoop's deadline), on this thread.
int run_realtime(Context& ctx, Peers& peers, DriveSite& site, DriveNodeService& service,
                 const ReleaseClock& clock, LoopSync::Lock& lk) {
  EventLogger events(ctx, site.node().events());
  std::int64_t next_beat = 0;
  int exit_code = launch::kExitOk;
  // Releases every inner period (a period without an inner loop): inner
  // release j is step m = j mod N of tick k = j / N.
  const auto n = static_cast<std::uint64_t>(site.inner_steps());
  for (std::uint64_t j = 0;;) {
    const std::int64_t release = clock.release_of(j);
    const std::int64_t due = site.deadline_ns();
    const std::int64_t wake = due > 0 ? std::min(due, release) : release;
    lk.unlock();
    (void)peers.poll();  // every wake, outside the lock: the heartbeat inbox never fills
    sleep_until_ns(wake);
    lk.lock();
    if (transport::ShutdownSignal::requested()) {
      exit_code = launch::kExitInterrupted;
      break;
    }
    const std::int64_t woke = monotonic_ns();
    if (site.deadline_ns() > 0 && woke >= site.deadline_ns()) service.write(site.on_deadline(woke));
    if (woke < release) continue;
    if (j == ctx.ticks * n) break;
    const std::uint64_t k = j / n;
    if (const auto m = static_cast<int>(j % n); m > 0) {
      service.write(site.inner(k, m, woke));  // late or not: one write per inner period
    } else {
      site.note_release(woke - release > ctx.period_ns / 2);
      if (woke >= clock.release_of(j + n) - ctx.period_ns / 20) {
        service.write(site.skip(k, woke));  // this machine stalled past the tick's deadline
      } else {
        service.write(site.begin_tick(k, woke));
      }
    }
    ++j;
    if (woke >= next_beat) {
      peers.announce(PeerState::running, site.tick(), site.node().rejected().total());
      next_beat = woke + 100'000'000;
    }
    events.drain(woke);
  }
  if (!site.tick_done()) service.write(site.on_deadline(std::numeric_limits<std::int64_t>::max()));
  events.flush();
  return exit_code;
}

nlohmann::json realtime_report(const Context& ctx, const DriveSite& site, const ReleaseClock& clock,
                               std::uint64_t recording_dropped) {
  const DriveSite::Stats& st = site.stats();
  return clock_report(ctx, {.t0_ns = clock.t0_ns,
                            .ticks = st.ticks,
                            .missed = st.missed_ticks,
                            .missed_on_time = st.missed_on_time,
                            .overruns = st.overruns,
                            .skipped = st.skipped_ticks,
                            .recording_dropped = recording_dropped,
                            .first_misses = &st.first_misses,
                            .latency_ns = &site.latency_ns(),
                            .latency_is = "release to actuation"});
}

// The drive this node runs: the simulated one, or one its executable registered.
std::unique_ptr<drive::Drive> make_node_drive(const Context& ctx, std::size_t manipulator,
                                              const std::vector<std::string>& args) {
  const scenario::ManipulatorSpec& m = ctx.scenario.manipulators[manipulator];
  if (m.drive == "local") return std::make_unique<LocalDrive>(ctx.scenario, manipulator);
  drive::DriveSpec spec;
  spec.manipulator_id = m.id;
  spec.period_s = ctx.scenario.period_s;
  spec.kt_N_per_A = m.nominal.force_constant_N_per_A;
  spec.current_limit_A = m.current_limit_A;
  spec.args = args;
  return drive::make_drive(m.drive, spec);
}

}  // namespace

int run_drive_node(Context& ctx, std::size_t manipulator, const std::vector<std::string>& args) {
  const scenario::Scenario& s = ctx.scenario;
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  const Role role = s.manipulators[manipulator].role == scenario::Role::master ? Role::master_node
                                                                               : Role::slave_node;
  const std::unique_ptr<drive::Drive> drive = make_node_drive(ctx, manipulator, args);
  const auto* local = dynamic_cast<const LocalDrive*>(drive.get());
  DriveSite site(s, manipulator, ctx.ticks, lockstep, *drive, local);
  DriveNodeIo io(ctx, manipulator);
  Peers peers(ctx, role, static_cast<std::uint32_t>(manipulator));
  const std::uint32_t mask = 1u << manipulator;
  peers.set_manipulators(mask);
  if (const StartupResult w = wait_for_site(ctx, peers, io); !w.ready()) return w.exit_code;
  std::int64_t t0 = monotonic_ns() + start_lead_ns(ctx);
  if (!lockstep && s.manipulators.size() > 1) {
    const StartupResult b = wait_at_start_barrier(ctx, peers, mask, start_lead_ns(ctx), t0);
    if (!b.ready()) return b.exit_code;
  }
  // The drive is started (its bus opened, the device checked) once the run
  // is about to begin, so that its own watchdog does not time out while the
  // peers are awaited.
  drive->start();
  // Tick k's inner step m is released at t0 + (k·N + m)·period/N.
  // t0 was taken before drive->start(), which may take a while: never in
  // the past.
  const ReleaseClock release{std::max(t0, monotonic_ns() + 1'000'000),
                             static_cast<double>(ctx.period_ns) / s.inner_steps()};
  announce_start(peers, release.t0_ns);
  ctx.log->info("manipulator {} ({}) on its {} drive: starting {} ticks in {} mode",
                s.manipulators[manipulator].id, manipulator, s.manipulators[manipulator].drive,
                ctx.ticks, to_string(ctx.options.mode));

  TruthStream truth_queue(ctx, io.truth_out, 1);
  RunWatch watch(ctx, peers);
  LoopSync sync;
  DriveNodeService service(ctx, io, site, sync, watch, truth_queue);
  std::optional<transport::DataListener> on_command;
  on_command.emplace(io.accel_in.node(), sync.locked(service));
  const std::int64_t wall_start = monotonic_ns();
  LoopSync::Lock lk = sync.lock();
  const int exit_code = lockstep ? run_lockstep(ctx, site, service, watch, sync, lk)
                                 : run_realtime(ctx, peers, site, service, release, lk);
  const std::int64_t wall_end = service.wall_end_ns() != 0 ? service.wall_end_ns() : monotonic_ns();
  sync.stop(lk);
  on_command.reset();
  if (exit_code != launch::kExitOk) {
    site.abort();
    ctx.log->warn("the drive brakes (zero current)");
  } else {
    drive->stop();
  }
  truth_queue.close();
  (void)io.truth_out.wait_for_acks(std::chrono::seconds(5));
  if (lockstep) (void)io.state_out.wait_for_acks(std::chrono::seconds(2));

  const double wall_s = static_cast<double>(wall_end - wall_start) * 1e-9;
  const std::uint64_t ticks = site.stats().ticks;
  nlohmann::json report = lockstep ? nlohmann::json::object()
                                   : realtime_report(ctx, site, release, truth_queue.dropped());
  report["wall_time_s"] = wall_s;
  report["ticks_per_second"] = wall_s > 0 ? static_cast<double>(ticks) / wall_s : 0.0;
  report["drive"] = s.manipulators[manipulator].drive;
  report["drive_fault_ticks"] = site.stats().fault_ticks;
  report["drive_comm_fault_ticks"] = site.stats().comm_fault_ticks;
  report["drive_faults"] = drive::describe_faults(site.faults());
  report["no_fresh_command_ticks"] = site.node().stats().no_fresh_command;
  report["manipulator"] = s.manipulators[manipulator].id;
  end_run(ctx, peers, to_string(role), exit_code, ticks, site.node().rejected(), report);
  return exit_code;
}

}  // namespace teleop::process
