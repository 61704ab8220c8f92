#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "teleop/control/node_safety.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/plant_loop.hpp"
#include "teleop/process/service.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/record/recording_queue.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/scenario/builders.hpp"

namespace teleop::process {

std::vector<std::size_t> parse_manipulator_list(const scenario::Scenario& s,
                                                const std::string& list) {
  if (list.empty()) return scenario::all_manipulators(s);
  std::vector<std::size_t> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string id = list.substr(start, comma - start);
    const auto index = s.find(id);
    if (!index) {
      throw std::invalid_argument("--manipulators: no manipulator with id '" + id +
                                  "' in the scenario");
    }
    if (std::find(out.begin(), out.end(), *index) != out.end()) {
      throw std::invalid_argument("--manipulators: '" + id + "' given twice");
    }
    out.push_back(*index);
    start = comma + 1;
  }
  return out;
}

namespace {

Role node_role(const scenario::Scenario& s, std::size_t i) {
  return s.manipulators[i].role == scenario::Role::master ? Role::master_node : Role::slave_node;
}

// Tick 0's release on CLOCK_MONOTONIC: `t0` (start_lead_ns from now, or
// the run's first clock's tick 0 on ours: wait_at_start_barrier); with the
// --start-offset-s test hook, the next whole multiple of the period after
// now + start_lead_ns, plus the offset.
std::int64_t first_release_ns(const Context& ctx, const PlantClock& clock, std::int64_t t0) {
  if (clock.start_offset_s) t0 = monotonic_ns() + start_lead_ns(ctx);
  if (clock.start_offset_s) {
    t0 = (t0 + ctx.period_ns - 1) / ctx.period_ns * ctx.period_ns +
         std::llround(*clock.start_offset_s * 1e9);
  }
  return t0;
}

// plant_sim's DDS side: each manipulator's sensor samples in its own
// partition (to its node only); the actuations of the local manipulators
// from theirs; the recorded truth.
struct PlantIo {
  PlantIo(Context& ctx, const std::vector<std::size_t>& local)
      : topics(ctx),
        actuation_sub(ctx.subscriber_for(local)),
        actuation_in(actuation_sub, topics.actuation),
        truth_out(ctx.publisher, topics.plant_truth) {
    sensor_pub.reserve(local.size());
    sensor_out.reserve(local.size());
    for (std::size_t g : local) {
      sensor_pub.push_back(ctx.publisher_for({g}));
      sensor_out.emplace_back(sensor_pub.back(), topics.sensor);
    }
  }
  Topics topics;
  std::vector<transport::Publisher> sensor_pub;
  std::vector<transport::Writer<msg::SensorSample>> sensor_out;
  transport::Subscriber actuation_sub;
  transport::Reader<msg::ActuationCommand> actuation_in;
  transport::Writer<msg::PlantTruth> truth_out;
};

// Waits until this site's nodes, the coordinator (and the recorder) are ready.
StartupResult wait_for_site(Context& ctx, Peers& peers, const PlantIo& io,
                            const std::vector<std::size_t>& local) {
  const scenario::Scenario& s = ctx.scenario;
  const bool recorder = ctx.options.expect_recorder;
  const auto nodes_ready = [&] {
    return std::all_of(local.begin(), local.end(), [&](std::size_t g) {
      return std::any_of(peers.all().begin(), peers.all().end(), [&](const auto& entry) {
        const PeerInfo& p = entry.second;
        return p.role == node_role(s, g) && p.instance == g && p.alive &&
               (p.state == PeerState::ready || p.state == PeerState::running);
      });
    });
  };
  const auto needed = static_cast<std::uint32_t>(local.size());
  return wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return nodes_ready() && peers.count(Role::coordinator, PeerState::ready) >= 1 &&
               (!recorder || peers.count(Role::recorder, PeerState::ready) >= 1) &&
               std::all_of(io.sensor_out.begin(), io.sensor_out.end(),
                           [](const auto& w) { return w.matched().current_count >= 1; }) &&
               io.actuation_in.matched().current_count >= needed &&
               (!recorder || io.truth_out.matched().current_count >= 1);
      },
      [&] {
        std::string missing;
        if (!nodes_ready()) missing += "the node(s) of";
        for (std::size_t g : local) missing += " " + s.manipulators[g].id;
        if (peers.count(Role::coordinator, PeerState::ready) == 0)
          missing += "; the function coordinator";
        if (recorder && peers.count(Role::recorder, PeerState::ready) == 0)
          missing += "; the recorder";
        return missing;
      });
}

// The per-sample work (on the DDS receive thread, under LoopSync's lock) and
// the writes of what the PlantLoop returns. Tick k's sensor samples go out;
// its actuations are collected until every local node's has come (lockstep)
// or the deadline passed (realtime); then finish() applies them.
class PlantService {
 public:
  PlantService(Context& ctx, PlantIo& io, PlantLoop& loop, LoopSync& sync, RunWatch& watch,
               TruthStream& truths, ReleaseClock clock)
      : ctx_(ctx),
        io_(io),
        loop_(loop),
        sync_(sync),
        watch_(watch),
        truths_(truths),
        clock_(clock),
        lockstep_(ctx.options.mode == Mode::lockstep) {}

  void operator()() {
    loop_.close_if_due(monotonic_ns());
    msg::ActuationCommand a{};
    transport::SampleInfo info;
    while (io_.actuation_in.take(a, info) > 0) {
      if (info.valid_data) loop_.on_actuation(a, monotonic_ns());
    }
    if (!loop_.complete()) return;
    finish();
    if (!lockstep_) return;
    if (loop_.tick() + 1 < ctx_.ticks) {
      begin_tick(loop_.tick() + 1);
    } else {
      loop_.end(ctx_.ticks);
      done_ = true;
      wall_end_ns_ = monotonic_ns();
      sync_.wake();
    }
  }

  void begin_tick(std::uint64_t tick) {
    // Its actuations are due a twentieth of a period before the next release.
    loop_.begin_tick(tick, clock_.release_of(tick + 1) - ctx_.period_ns / 20);
    watch_.progress();
    for (std::size_t l = 0; l < loop_.local_count(); ++l) {
      write_stamped(ctx_, io_.sensor_out[l], loop_.sensor_sample(l, monotonic_ns()),
                    StreamId::sensor, loop_.events());
    }
  }

  void finish() {
    loop_.finish();
    for (std::size_t l = 0; l < loop_.local_count(); ++l) truths_.push(loop_.truths()[l]);
  }

  bool done() const noexcept { return done_; }
  std::int64_t wall_end_ns() const noexcept { return wall_end_ns_; }

 private:
  Context& ctx_;
  PlantIo& io_;
  PlantLoop& loop_;
  LoopSync& sync_;
  RunWatch& watch_;
  TruthStream& truths_;
  ReleaseClock clock_;
  bool lockstep_;
  bool done_ = false;
  std::int64_t wall_end_ns_ = 0;
};

// Lockstep: the plant owns simulated time; the run ends when every tick is
// finished (or on a stall: no actuation within --stall-timeout).
int run_lockstep(Context& ctx, PlantLoop& loop, PlantService& service, RunWatch& watch,
                 LoopSync& sync, LoopSync::Lock& lk) {
  EventLogger events(ctx, loop.events());
  service.begin_tick(0);
  service();  // what arrived before the listener was installed
  const MainLoopHooks hooks{.finished = [&] { return service.done(); },
                            .tick = [&] { return loop.tick(); },
                            .started = [] { return true; },
                            .waiting_for =
                                [&] {
                                  std::string who;
                                  for (std::size_t g : loop.missing())
                                    who +=
                                        (who.empty() ? "" : ", ") + ctx.scenario.manipulators[g].id;
                                  return "the actuation of " + who;
                                },
                            .timed = nullptr,
                            .period_ns = 0};
  return run_main_loop(ctx, watch, sync, lk, events, loop.rejected(), hooks);
}

// Realtime: tick k is released at t0 + k·period on this plant's clock. Its
// actuations are due by the deadline; a tick the listener has not finished
// by the next release missed it.
int run_realtime(Context& ctx, Peers& peers, PlantLoop& loop, PlantService& service,
                 const ReleaseClock& clock, LoopSync::Lock& lk) {
  EventLogger events(ctx, loop.events());
  std::int64_t next_beat = 0;
  int exit_code = launch::kExitOk;
  for (std::uint64_t next = 0;; ++next) {
    lk.unlock();
    (void)peers.poll();  // every tick, outside the lock: the heartbeat inbox never fills
    const std::int64_t release = clock.release_of(next);
    sleep_until_ns(release);
    lk.lock();
    if (!loop.finished_tick()) {
      loop.count_missed();
      service.finish();
    }
    if (transport::ShutdownSignal::requested()) {
      exit_code = launch::kExitInterrupted;
      break;
    }
    if (next == ctx.ticks) {
      loop.end(ctx.ticks);
      break;
    }
    const std::int64_t woke = monotonic_ns();
    loop.note_release(woke - release > ctx.period_ns / 2);
    if (woke >= clock.release_of(next + 1) - ctx.period_ns / 20) {
      // The plant's own machine stalled past this tick's deadline: the tick
      // is integrated with the held current and not published. Publishing
      // every passed tick at once would make each node act on each in turn
      // before any command could come (and HOLD on the tick age); the
      // nodes' observers take the gap in ticks.
      loop.skip(next);
      service.finish();
    } else {
      service.begin_tick(next);
    }
    if (woke >= next_beat) {
      peers.announce(PeerState::running, loop.tick(), loop.rejected().total());
      next_beat = woke + 100'000'000;
    }
    events.drain(woke);
  }
  events.flush();
  return exit_code;
}

nlohmann::json realtime_report(const Context& ctx, const PlantLoop& loop, const ReleaseClock& clock,
                               double skew_ppm, std::uint64_t recording_dropped) {
  const PlantLoop::Stats& st = loop.stats();
  nlohmann::json r = clock_report(ctx, {.t0_ns = clock.t0_ns,
                                        .ticks = loop.tick(),
                                        .missed = st.missed_ticks,
                                        .missed_on_time = st.missed_on_time,
                                        .overruns = st.overruns,
                                        .skipped = st.skipped_ticks,
                                        .recording_dropped = recording_dropped,
                                        .first_misses = &st.first_misses,
                                        .latency_ns = &loop.latency_ns()});
  // Tick k is released at t0 + round(k·period·(1 + skew)).
  r["clock_skew_ppm"] = skew_ppm;
  r["drive_watchdog_ticks"] = st.drive_watchdog_ticks;
  r["late_actuations"] = st.late_actuations;
  return r;
}

}  // namespace

int run_plant(Context& ctx, const std::vector<std::size_t>& local, const PlantClock& clock) {
  if (ctx.scenario.inner_steps() > 1) {
    throw std::invalid_argument(
        "inner_period_s: plant_sim runs one step per period_s; an inner loop runs in the nodes of "
        "local drives (no plant_sim)");
  }
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  PlantLoop loop(ctx.scenario, local, ctx.ticks, lockstep);
  PlantIo io(ctx, local);
  Peers peers(ctx, Role::plant_sim, static_cast<std::uint32_t>(local.front()));
  std::uint32_t local_mask = 0;
  for (std::size_t g : local) local_mask |= 1u << g;
  peers.set_manipulators(local_mask);
  if (const StartupResult w = wait_for_site(ctx, peers, io, local); !w.ready()) return w.exit_code;
  std::int64_t t0 = monotonic_ns() + start_lead_ns(ctx);
  if (!lockstep && local.size() < ctx.scenario.manipulators.size()) {
    const StartupResult barrier =
        wait_at_start_barrier(ctx, peers, local_mask, start_lead_ns(ctx), t0);
    if (!barrier.ready()) return barrier.exit_code;
  }
  // Release of tick k on this plant's clock (skewed when asked: a test hook).
  const ReleaseClock release{first_release_ns(ctx, clock, t0),
                             static_cast<double>(ctx.period_ns) * (1.0 + clock.skew_ppm * 1e-6)};
  announce_start(peers, release.t0_ns);
  ctx.log->info("all peers ready: starting {} ticks in {} mode", ctx.ticks,
                to_string(ctx.options.mode));
  if (clock.start_offset_s || clock.skew_ppm != 0.0) {
    ctx.log->warn("test clock: start offset {} s, skew {} ppm (plant_sim test hooks)",
                  clock.start_offset_s ? fmt::format("{}", *clock.start_offset_s) : "none",
                  clock.skew_ppm);
  }

  TruthStream truth_queue(ctx, io.truth_out, local.size());
  RunWatch watch(ctx, peers);
  LoopSync sync;
  PlantService service(ctx, io, loop, sync, watch, truth_queue, release);
  std::optional<transport::DataListener> on_actuation;
  on_actuation.emplace(io.actuation_in.node(), sync.locked(service));
  const std::int64_t wall_start = monotonic_ns();
  LoopSync::Lock lk = sync.lock();
  const int exit_code = lockstep ? run_lockstep(ctx, loop, service, watch, sync, lk)
                                 : run_realtime(ctx, peers, loop, service, release, lk);
  const std::int64_t wall_end = service.wall_end_ns() != 0 ? service.wall_end_ns() : monotonic_ns();
  sync.stop(lk);
  on_actuation.reset();
  const double wall_s = static_cast<double>(wall_end - wall_start) * 1e-9;
  truth_queue.close();
  (void)io.truth_out.wait_for_acks(std::chrono::seconds(5));

  const auto ticks = loop.tick();
  nlohmann::json report =
      lockstep ? nlohmann::json::object()
               : realtime_report(ctx, loop, release, clock.skew_ppm, truth_queue.dropped());
  report["wall_time_s"] = wall_s;
  report["ticks_per_second"] = wall_s > 0 ? static_cast<double>(ticks) / wall_s : 0.0;
  if (lockstep) {
    ctx.log->info("{} ticks in {:.3f} s ({:.0f} ticks/s)", ticks, wall_s,
                  wall_s > 0 ? static_cast<double>(ticks) / wall_s : 0.0);
  }
  end_run(ctx, peers, "plant_sim", exit_code, ticks, loop.rejected(), report);
  return exit_code;
}

}  // namespace teleop::process
