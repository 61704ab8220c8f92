#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "teleop/control/node_safety.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/process/loop_sync.hpp"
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

double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

Role node_role(const scenario::Scenario& s, std::size_t i) {
  return s.manipulators[i].role == scenario::Role::master ? Role::master_node : Role::slave_node;
}

// Realtime with one plant_sim per site: a start barrier. Each waits READY
// until every manipulator's plant_sim is; the one that simulates
// manipulator 0 then starts the run, and the others start when they see it
// running, so tick k of every site is released within about a one-way
// heartbeat latency of the others' (before each clock's own phase and
// drift), and the trace's rows, which join the sites by tick, are of nearly
// the same instant.
StartupResult wait_at_start_barrier(Context& ctx, Peers& peers, std::uint32_t local_mask) {
  const std::size_t n = ctx.scenario.manipulators.size();
  const bool leader = (local_mask & 1u) != 0;
  const std::uint32_t all_mask = (1u << n) - 1u;
  const auto plants_ready = [&] {
    std::uint32_t seen = local_mask;
    for (const auto& [key, p] : peers.all()) {
      if (p.role == Role::plant_sim && p.alive &&
          (p.state == PeerState::ready || p.state == PeerState::running)) {
        seen |= p.manipulators;
      }
    }
    return seen == all_mask;
  };
  const auto leader_running = [&] {
    for (const auto& [key, p] : peers.all()) {
      if (p.role == Role::plant_sim && p.alive && p.state == PeerState::running &&
          (p.manipulators & 1u)) {
        return true;
      }
    }
    return false;
  };
  peers.announce(PeerState::ready);
  return wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] { return leader ? plants_ready() : leader_running(); },
      [&] {
        return leader ? std::string("the other sites' plant_sims")
                      : "the plant_sim of " + ctx.scenario.manipulators[0].id + " to start";
      },
      PeerState::ready);
}

// Tick 0's release on CLOCK_MONOTONIC: 20 ms from now (after the barrier:
// from when the run's first plant_sim announced it is running, plus the
// heartbeat's latency); with the --start-offset-s test hook, the next whole
// multiple of the period after that, plus the offset.
std::int64_t first_release_ns(const Context& ctx, const PlantClock& clock) {
  std::int64_t t0 = monotonic_ns() + 20'000'000;
  if (clock.start_offset_s) {
    t0 = (t0 + ctx.period_ns - 1) / ctx.period_ns * ctx.period_ns +
         std::llround(*clock.start_offset_s * 1e9);
  }
  return t0;
}

}  // namespace

int run_plant(Context& ctx, const std::vector<std::size_t>& local, const PlantClock& clock) {
  const scenario::Scenario& s = ctx.scenario;
  const std::size_t n = s.manipulators.size();
  const std::size_t nl = local.size();
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  control::PlantSimulator plant(scenario::plant_config(s, local));
  // Scenario index → local index (or −1 when another plant_sim simulates it).
  std::array<int, control::kMaxManipulators> local_of{};
  local_of.fill(-1);
  for (std::size_t l = 0; l < nl; ++l) local_of[local[l]] = static_cast<int>(l);

  Topics topics(ctx);
  // Each manipulator's sensor samples in its own partition (to its node
  // only); the actuations of the local manipulators from theirs.
  std::vector<transport::Publisher> sensor_pub;
  std::vector<transport::Writer<msg::SensorSample>> sensor_out;
  sensor_pub.reserve(nl);
  sensor_out.reserve(nl);
  for (std::size_t g : local) {
    sensor_pub.push_back(ctx.publisher_for({g}));
    sensor_out.emplace_back(sensor_pub.back(), topics.sensor);
  }
  const transport::Subscriber actuation_sub = ctx.subscriber_for(local);
  transport::Reader<msg::ActuationCommand> actuation_in(actuation_sub, topics.actuation);
  transport::Writer<msg::PlantTruth> truth_out(ctx.publisher, topics.plant_truth);
  Peers peers(ctx, Role::plant_sim, static_cast<std::uint32_t>(local.front()));
  std::uint32_t local_mask = 0;
  for (std::size_t g : local) local_mask |= 1u << g;
  peers.set_manipulators(local_mask);

  const auto needed = static_cast<std::uint32_t>(nl);
  const auto nodes_ready = [&] {
    for (std::size_t g : local) {
      bool found = false;
      for (const auto& [key, p] : peers.all()) {
        if (p.role == node_role(s, g) && p.instance == g && p.alive &&
            (p.state == PeerState::ready || p.state == PeerState::running)) {
          found = true;
        }
      }
      if (!found) return false;
    }
    return true;
  };
  const StartupResult waited = wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return nodes_ready() && peers.count(Role::coordinator, PeerState::ready) >= 1 &&
               (!ctx.options.expect_recorder || peers.count(Role::recorder, PeerState::ready) >= 1) &&
               std::all_of(sensor_out.begin(), sensor_out.end(),
                           [](const auto& w) { return w.matched().current_count >= 1; }) &&
               actuation_in.matched().current_count >= needed &&
               (!ctx.options.expect_recorder || truth_out.matched().current_count >= 1);
      },
      [&] {
        std::string missing;
        if (!nodes_ready()) missing += "the node(s) of";
        for (std::size_t g : local) missing += " " + s.manipulators[g].id;
        if (peers.count(Role::coordinator, PeerState::ready) == 0) missing += "; the function coordinator";
        if (ctx.options.expect_recorder && peers.count(Role::recorder, PeerState::ready) == 0) {
          missing += "; the recorder";
        }
        return missing;
      });
  if (!waited.ready()) return waited.exit_code;
  if (!lockstep && nl < n) {
    const StartupResult barrier = wait_at_start_barrier(ctx, peers, local_mask);
    if (!barrier.ready()) return barrier.exit_code;
  }
  const std::int64_t t0 = first_release_ns(ctx, clock);
  peers.announce(PeerState::running);
  ctx.log->info("all peers ready: starting {} ticks in {} mode", ctx.ticks, to_string(ctx.options.mode));
  if (clock.start_offset_s || clock.skew_ppm != 0.0) {
    ctx.log->warn("test clock: start offset {} s, skew {} ppm (plant_sim test hooks)",
                  clock.start_offset_s ? fmt::format("{}", *clock.start_offset_s) : "none",
                  clock.skew_ppm);
  }

  // The recording stream is written from its own thread (see RecordingQueue),
  // in batches: one message per kRecordingBatch ticks.
  record::RecordingQueue<msg::PlantTruth> truth_queue(
      8192, [&](const msg::PlantTruth& t) { (void)truth_out.write_deferred(t, ctx.tick_stamp_ns(t.tick)); },
      [&] { truth_out.flush(); }, kRecordingBatch * nl);

  struct Applied {
    msg::ActuationCommand cmd{};
    bool have = false;
    bool this_tick = false;
    std::int64_t received_ns = 0;
  };
  std::array<Applied, control::kMaxManipulators> applied{};
  std::array<double, control::kMaxManipulators> currents{};
  std::array<std::int64_t, control::kMaxManipulators> published_ns{};
  std::vector<float> latencies_us;
  latencies_us.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(ctx.ticks, 20'000'000)) * nl);
  RejectCounts rejected;
  std::uint64_t late_actuations = 0;
  std::uint64_t missed_ticks = 0;     // realtime: some actuation did not arrive in its period
  std::uint64_t overruns = 0;         // realtime: the plant itself woke more than half a period late
  // Realtime: missed ticks that the plant itself released on time (within
  // half a period): the misses of the control path, net of the plant's own
  // machine's lateness.
  std::uint64_t missed_on_time = 0;
  bool released_late = false;         // the tick in flight was released more than half a period late
  std::uint64_t skipped_ticks = 0;    // realtime: woke after the tick's deadline: not published
  std::vector<std::uint64_t> first_misses;  // the first missed ticks, for diagnosis
  // The drive's own watchdog: no actuation for longer than safe_after_s, or
  // a node that announced SAFE, means zero current.
  std::array<bool, control::kMaxManipulators> safe_latched{};
  std::array<std::uint64_t, control::kMaxManipulators> last_on_time{};
  const auto drive_timeout_ticks = static_cast<std::uint64_t>(
      std::ceil(s.safety.safe_after_s / s.period_s - 1e-9));
  std::uint64_t drive_watchdog_ticks = 0;
  first_misses.reserve(64);
  std::uint64_t k = 0;
  int exit_code = launch::kExitOk;
  const std::int64_t margin_ns = ctx.period_ns / 20;  // left for integrating and publishing
  // Release of tick k on this plant's clock (skewed when asked: a test hook).
  const double scaled_period_ns = static_cast<double>(ctx.period_ns) * (1.0 + clock.skew_ppm * 1e-6);
  const auto release_of = [&](std::uint64_t tick) {
    return t0 + static_cast<std::int64_t>(std::llround(static_cast<double>(tick) * scaled_period_ns));
  };
  const std::int64_t wall_start = monotonic_ns();
  std::int64_t next_beat = 0;

  // `open`: realtime, the tick's deadline has not passed yet (an actuation
  // for it arriving later is late, not applied).
  const auto take_actuations = [&](std::uint64_t tick, bool open) {
    msg::ActuationCommand a{};
    transport::SampleInfo info;
    while (actuation_in.take(a, info) > 0) {
      if (!info.valid_data) continue;
      if (a.manipulator >= n) {
        ++rejected.unknown_manipulator;
        continue;
      }
      const int l = local_of[a.manipulator];
      if (l < 0) continue;  // simulated by another plant_sim
      if (!std::isfinite(a.current_A)) {
        ++rejected.non_finite;
        continue;
      }
      Applied& slot = applied[static_cast<std::size_t>(l)];
      if (a.mode == static_cast<std::uint8_t>(control::NodeMode::safe) && a.current_A == 0.0) {
        // A node going SAFE: zero current at once, whatever the tick.
        if (!safe_latched[static_cast<std::size_t>(l)]) {
          ctx.log->warn("tick {}: {} went SAFE: holding zero current", tick,
                        s.manipulators[a.manipulator].id);
        }
        safe_latched[static_cast<std::size_t>(l)] = true;
        continue;
      }
      if (a.tick != tick || slot.this_tick || !open) {
        if (!lockstep && (a.tick < tick || (a.tick == tick && !open && !slot.this_tick))) {
          ++late_actuations;
        } else {
          ++rejected.stale_or_duplicate;
        }
        continue;
      }
      slot.cmd = a;
      slot.have = true;
      slot.this_tick = true;
      safe_latched[static_cast<std::size_t>(l)] = false;
      last_on_time[static_cast<std::size_t>(l)] = tick;
      slot.received_ns = monotonic_ns();
    }
  };
  const auto all_arrived = [&] {
    for (std::size_t l = 0; l < nl; ++l) {
      if (!applied[l].this_tick) return false;
    }
    return true;
  };

  // Tick k's sensor samples go out; its actuations are collected (on the
  // DDS receive thread, see LoopSync) until every local node's has come
  // (lockstep) or the deadline passed (realtime); then finish(k) applies
  // them and integrates to k + 1.
  bool tick_open = false;      // collecting tick k's actuations
  bool tick_finished = true;   // finish(k) done
  bool run_done = false;       // lockstep: every tick finished
  std::int64_t tick_began_ns = 0;
  std::int64_t tick_deadline_ns = 0;  // realtime
  std::int64_t wall_end = 0;
  const auto begin_tick = [&](std::uint64_t tick) {
    k = tick;
    tick_open = true;
    tick_finished = false;
    tick_began_ns = monotonic_ns();
    tick_deadline_ns = release_of(tick + 1) - margin_ns;
    for (std::size_t l = 0; l < nl; ++l) {
      applied[l].this_tick = false;
      msg::SensorSample out{};
      out.manipulator = static_cast<std::uint8_t>(local[l]);
      out.tick = tick;
      out.position_m = plant.measured_position(l);
      out.applied_current_A = currents[l];
      out.publish_ns = monotonic_ns();
      published_ns[l] = out.publish_ns;
      const transport::Status st = lockstep ? sensor_out[l].write(out, ctx.tick_stamp_ns(tick))
                                            : sensor_out[l].write(out);
      if (!st) ctx.log->warn("sensor write for tick {} failed: {}", tick, st.text());
    }
  };
  const auto finish = [&] {
    const double t = static_cast<double>(k) * s.period_s;
    tick_open = false;
    tick_finished = true;
    for (std::size_t l = 0; l < nl; ++l) {
      Applied& a = applied[l];
      // Realtime: a missing actuation holds the previous current (ZOH),
      // up to the drive watchdog.
      currents[l] = a.have ? a.cmd.current_A : 0.0;
      const bool starved = !lockstep && s.safety.watchdog && a.have &&
                           k - last_on_time[l] > drive_timeout_ticks;
      if (safe_latched[l] || starved) {
        currents[l] = 0.0;
        if (starved) ++drive_watchdog_ticks;
      }
      if (a.this_tick) {
        latencies_us.push_back(static_cast<float>(static_cast<double>(a.received_ns - published_ns[l]) * 1e-3));
      }
      const control::PlantTruthSample truth = plant.truth(l, t);
      msg::PlantTruth out{};
      out.manipulator = static_cast<std::uint8_t>(local[l]);
      out.tick = k;
      out.position_m = truth.x_m;
      out.velocity_m_s = truth.v_m_s;
      out.current_A = currents[l];
      out.external_force_N = truth.f_ext_N;
      out.has_operator = truth.has_operator;
      out.x_h_m = truth.op.x_h_m;
      out.f_op_N = truth.op.f_op_N;
      out.has_environment = truth.has_environment;
      out.x_e_m = truth.env.x_e_m;
      out.f_env_N = truth.env.f_env_N;
      out.contact = truth.env.contact;
      out.applied_tick = a.have ? a.cmd.tick : 0;
      out.accel_m_s2 = a.have ? a.cmd.accel_m_s2 : 0.0;
      out.fhat_ext_N = a.have ? a.cmd.fhat_ext_N : 0.0;
      out.fhat_dis_N = a.have ? a.cmd.fhat_dis_N : 0.0;
      out.node_mode = a.have ? a.cmd.mode : 0;
      if (safe_latched[l] || starved) out.node_mode = static_cast<std::uint8_t>(control::NodeMode::safe);
      out.limit_flags = a.have ? a.cmd.limit_flags : 0u;
      out.command_tick = a.have ? a.cmd.command_tick : 0u;
      out.actuation_on_time = a.this_tick;
      out.latency_us = a.this_tick ? static_cast<double>(a.received_ns - published_ns[l]) * 1e-3 : -1.0;
      if (lockstep) {
        truth_queue.push(out);
      } else {
        (void)truth_queue.try_push(out);
      }
    }
    plant.advance(t, currents.data());
  };

  LoopSync sync;
  const auto service = [&] {
    if (!lockstep && tick_open && monotonic_ns() >= tick_deadline_ns) tick_open = false;
    take_actuations(k, tick_open);
    if (!tick_open || !all_arrived()) return;
    finish();
    if (!lockstep) return;
    if (k + 1 < ctx.ticks) {
      begin_tick(k + 1);
    } else {
      k = ctx.ticks;
      run_done = true;
      wall_end = monotonic_ns();
      sync.wake();
    }
  };
  std::optional<transport::DataListener> on_actuation;
  on_actuation.emplace(actuation_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  const auto beat = [&] {
    const std::int64_t now = monotonic_ns();
    if (now >= next_beat) {
      peers.announce(PeerState::running, k, rejected.total());
      next_beat = now + 100'000'000;
    }
  };
  if (lockstep) {
    begin_tick(0);
    service();  // what arrived before the listener was installed
    const auto stall_ns = static_cast<std::int64_t>(ctx.options.stall_timeout_s * 1e9);
    while (!run_done) {
      if (transport::ShutdownSignal::requested()) {
        exit_code = launch::kExitInterrupted;
        break;
      }
      if (monotonic_ns() - tick_began_ns > stall_ns) {
        std::string who;
        for (std::size_t l = 0; l < nl; ++l) {
          if (!applied[l].this_tick) who += (who.empty() ? "" : ", ") + s.manipulators[local[l]].id;
        }
        ctx.log->error("no actuation for tick {} from {} within {} s: giving up", k, who,
                       ctx.options.stall_timeout_s);
        exit_code = launch::kExitFailure;
        break;
      }
      beat();
      sync.sleep_towards(lk, 0, 0);
    }
  } else {
    // Tick k is released at t0 + k·period. Its actuations are due by the
    // deadline (a twentieth of a period before the next release); a tick
    // the listener has not finished by the next release missed it.
    for (std::uint64_t next = 0;; ++next) {
      lk.unlock();
      const std::int64_t release = release_of(next);
      sleep_until_ns(release);
      lk.lock();
      if (!tick_finished) {
        ++missed_ticks;
        if (!released_late) ++missed_on_time;
        if (first_misses.size() < 64) first_misses.push_back(k);
        finish();
      }
      if (transport::ShutdownSignal::requested()) {
        exit_code = launch::kExitInterrupted;
        break;
      }
      if (next == ctx.ticks) {
        k = ctx.ticks;
        break;
      }
      const std::int64_t woke = monotonic_ns();
      released_late = woke - release > ctx.period_ns / 2;
      if (released_late) ++overruns;
      if (woke >= release_of(next + 1) - margin_ns) {
        // The plant's own machine stalled past this tick's deadline: the
        // tick is integrated with the held current and not published.
        // Publishing every passed tick at once would make each node act on
        // each in turn before any command could come (and HOLD on the tick
        // age); the nodes' observers take the gap in ticks.
        k = next;
        for (std::size_t l = 0; l < nl; ++l) applied[l].this_tick = false;
        ++missed_ticks;
        ++skipped_ticks;
        if (first_misses.size() < 64) first_misses.push_back(k);
        finish();
        beat();
        continue;
      }
      begin_tick(next);
      beat();
    }
  }
  if (wall_end == 0) wall_end = monotonic_ns();
  sync.stop(lk);
  on_actuation.reset();
  const double wall_s = static_cast<double>(wall_end - wall_start) * 1e-9;

  truth_queue.close();
  (void)truth_out.wait_for_acks(std::chrono::seconds(5));
  peers.announce(exit_code == launch::kExitOk ? PeerState::done : PeerState::failed, k,
                 rejected.total());

  nlohmann::json report{{"ticks", k},
                        {"wall_time_s", wall_s},
                        {"ticks_per_second", wall_s > 0 ? static_cast<double>(k) / wall_s : 0.0},
                        {"rejected", rejected.to_json()},
                        {"rejected_samples", rejected.total()},
                        {"exit_code", exit_code}};
  if (!lockstep) {
    const double ticks = std::max<double>(1.0, static_cast<double>(k));
    report["deadline_miss_fraction"] = static_cast<double>(missed_ticks) / ticks;
    // Where tick 0 fell in the period of CLOCK_MONOTONIC, and the clock's
    // skew: two sites' phases can be compared from their reports.
    report["clock_phase_us"] = static_cast<double>(t0 % ctx.period_ns) * 1e-3;
    report["clock_t0_ns"] = t0;  // tick k is released at t0 + round(k·period·(1 + skew))
    report["clock_skew_ppm"] = clock.skew_ppm;
    report["deadline_missed_ticks"] = missed_ticks;
    report["deadline_miss_on_time_fraction"] = static_cast<double>(missed_on_time) / ticks;
    report["plant_overruns"] = overruns;
    report["skipped_ticks"] = skipped_ticks;
    report["drive_watchdog_ticks"] = drive_watchdog_ticks;
    report["recording_dropped"] = truth_queue.dropped();
    report["first_missed_ticks"] = first_misses;
    report["late_actuations"] = late_actuations;
    report["latency_samples"] = latencies_us.size();
    report["latency_p50_us"] = percentile(latencies_us, 0.50);
    report["latency_p99_us"] = percentile(latencies_us, 0.99);
    report["latency_max_us"] =
        latencies_us.empty() ? 0.0 : *std::max_element(latencies_us.begin(), latencies_us.end());
    ctx.log->info("deadline misses {} of {} ticks; latency p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us",
                  missed_ticks, k, report["latency_p50_us"].get<double>(),
                  report["latency_p99_us"].get<double>(), report["latency_max_us"].get<double>());
  } else {
    ctx.log->info("{} ticks in {:.3f} s ({:.0f} ticks/s)", k, wall_s,
                  wall_s > 0 ? static_cast<double>(k) / wall_s : 0.0);
  }
  write_report(ctx, "plant_sim", report);
  return exit_code;
}

}  // namespace teleop::process
