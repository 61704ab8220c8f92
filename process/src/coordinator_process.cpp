#include <array>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/per_node_server.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/record/recording_queue.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/scenario/builders.hpp"

namespace teleop::process {

int run_coordinator(Context& ctx, std::uint32_t instance, bool standby) {
  const scenario::Scenario& s = ctx.scenario;
  const std::size_t n = s.manipulators.size();
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  control::FunctionCoordinator coordinator = scenario::make_coordinator(s);
  control::CoordinatorOutput out = coordinator.make_output();

  Topics topics(ctx);
  transport::Reader<msg::ManipulatorState> state_in(ctx.subscriber, topics.state);
  transport::Qos accel_qos = topics.accel.qos();
  if (ctx.options.mode == Mode::realtime) {
    accel_qos.exclusive_ownership(standby ? kStandbyStrength : kPrimaryStrength);
  }
  // Each node's commands in its manipulator's partition: to that node only.
  std::vector<transport::Publisher> accel_pub;
  std::vector<transport::Writer<msg::AccelerationCommand>> accel_out;
  accel_pub.reserve(n);
  accel_out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    accel_pub.push_back(ctx.publisher_for({i}));
    accel_out.emplace_back(accel_pub.back(), topics.accel, accel_qos);
  }
  const auto commands_matched = [&] {
    std::uint32_t matched = 0;
    for (const auto& w : accel_out) matched += w.matched().current_count >= 1 ? 1 : 0;
    return matched;
  };
  transport::Writer<msg::FunctionStatus> status_out(ctx.publisher, topics.function_status);
  Peers peers(ctx, Role::coordinator, instance);

  const auto needed = static_cast<std::uint32_t>(n);
  const StartupResult waited = wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return state_in.matched().current_count >= needed && commands_matched() >= needed &&
               (!ctx.options.expect_recorder || status_out.matched().current_count >= 1);
      },
      [&] {
        return fmt::format("{} nodes to match (state writers {}, command readers {}){}", n,
                           state_in.matched().current_count, commands_matched(),
                           ctx.options.expect_recorder && status_out.matched().current_count == 0
                               ? " and the recorder"
                               : "");
      });
  if (!waited.ready()) return waited.exit_code;
  peers.announce(PeerState::ready);
  ctx.log->info("function coordinator{} ready: {} functions over {} manipulators",
                standby ? " (hot standby)" : "", n, n);

  // The recording stream is written from its own thread (see RecordingQueue),
  // in batches: one message per kRecordingBatch ticks.
  record::RecordingQueue<msg::FunctionStatus> status_queue(
      8192, [&](const msg::FunctionStatus& f) { (void)status_out.write_deferred(f, ctx.tick_stamp_ns(f.tick)); },
      [&] { status_out.flush(); }, kRecordingBatch);

  // Lockstep: the gathered tick, exactly as teleop_sim computes it (every
  // node's state of tick k, then one step for all).
  struct Latest {
    bool valid = false;
    std::uint64_t tick = 0;
    double x = 0, v = 0, f = 0;
    std::int64_t sensor_ns = 0;
  };
  std::array<Latest, control::kMaxManipulators> latest{};
  // Realtime: every node served at its own rhythm (see PerNodeServer).
  std::optional<PerNodeServer> server;
  if (!lockstep) {
    server.emplace(coordinator, PerNodeServer::Config{n, s.period_s, s.safety.watchdog,
                                                      s.safety.hold_after_s,
                                                      s.safety.reengage_rate_m_per_s});
  }
  RejectCounts rejected;
  std::uint64_t next_tick = 0;     // lockstep: lowest tick not yet computed; realtime: served ticks
  std::uint64_t serves = 0;        // realtime: commands computed
  std::optional<std::uint64_t> last_status_tick;  // realtime: newest tick recorded
  const int ni = static_cast<int>(n);
  control::Vec x(ni), v(ni), f(ni);
  RunWatch watch(ctx, peers);
  bool started = false;  // a node state has been accepted
  int exit_code = launch::kExitOk;
  bool realtime_done = false;

  const auto status_of = [&](std::uint64_t tick, const control::CoordinatorOutput& o) {
    msg::FunctionStatus fs{};
    fs.coordinator_id = instance;
    fs.tick = tick;
    fs.n = static_cast<std::uint8_t>(n);
    for (std::size_t j = 0; j < n; ++j) {
      const int jj = static_cast<int>(j);
      fs.eps[j] = o.eps(jj);
      fs.eps_rate[j] = o.eps_rate(jj);
      fs.v[j] = o.v(jj);
    }
    fs.eps_x = o.eps_x;
    fs.eps_f = o.eps_f;
    return fs;
  };
  const auto write_command = [&](std::size_t i, std::uint64_t tick, double accel, bool hold,
                                 bool force_limited, std::int64_t sensor_ns) {
    msg::AccelerationCommand cmd{};
    cmd.manipulator = static_cast<std::uint8_t>(i);
    cmd.tick = tick;
    cmd.accel_m_s2 = accel;
    cmd.mode = hold ? 1 : 0;
    cmd.limit_flags = force_limited ? control::limit_force : 0u;
    cmd.coordinator_id = instance;
    cmd.sensor_publish_ns = sensor_ns;
    const transport::Status st = lockstep ? accel_out[i].write(cmd, ctx.tick_stamp_ns(tick))
                                          : accel_out[i].write(cmd);
    if (!st) ctx.log->warn("command write for tick {} failed: {}", tick, st.text());
  };

  bool computed_any = false;
  const auto compute_lockstep = [&](std::uint64_t tick) {
    if (!computed_any && tick > 0) {
      coordinator.begin_reengage(s.safety.reengage_rate_m_per_s);
      ctx.log->warn("joining a running system at tick {}: re-engaging", tick);
    }
    computed_any = true;
    for (std::size_t i = 0; i < n; ++i) {
      const int ii = static_cast<int>(i);
      x(ii) = latest[i].x;
      v(ii) = latest[i].v;
      f(ii) = latest[i].f;
    }
    coordinator.step(static_cast<double>(tick) * s.period_s, x, v, f, out);
    for (std::size_t i = 0; i < n; ++i) {
      write_command(i, tick, out.a(static_cast<int>(i)), false, out.force_limited, latest[i].sensor_ns);
    }
    status_queue.push(status_of(tick, out));
    next_tick = tick + 1;
    watch.progress();
  };

  // Realtime: answers every node whose new state is in, each at once.
  bool logged_join = false;
  const auto serve_pending = [&] {
    if (!server->ready()) return;
    bool wrote = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!server->pending(i)) continue;
      const PerNodeServer::Served r = server->serve(i, monotonic_ns());
      write_command(i, r.tick, r.accel_m_s2, r.hold, r.force_limited, r.sensor_publish_ns);
      wrote = true;
      ++serves;
      // One recorded status per tick: the first serve of each new tick.
      if (!last_status_tick || r.tick > *last_status_tick) {
        (void)status_queue.try_push(status_of(r.tick, server->output(i)));
        last_status_tick = r.tick;
      }
      if (r.joined && !logged_join) {
        logged_join = true;
        ctx.log->warn("joining a running system at tick {}: re-engaging", r.tick);
      }
      if (r.event == PerNodeServer::Event::hold_began) {
        ctx.log->warn("tick {}: state of {} is {:.1f} ms old: system HOLD", r.tick,
                      s.manipulators[r.stale_node].id, static_cast<double>(r.stale_age_ns) * 1e-6);
      } else if (r.event == PerNodeServer::Event::reengaged) {
        ctx.log->warn("tick {}: every node fresh again: re-engaging", r.tick);
      }
    }
    if (wrote) watch.progress();
    bool all_last = true;
    std::uint64_t oldest = UINT64_MAX;
    for (std::size_t i = 0; i < n; ++i) {
      all_last = all_last && server->tick(i) + 1 >= ctx.ticks;
      oldest = std::min(oldest, server->tick(i) + 1);
    }
    next_tick = oldest;
    if (all_last) realtime_done = true;
  };

  // Per-sample work, on the DDS receive thread (see LoopSync); the main
  // thread below does the timed work.
  LoopSync sync;
  const auto run_finished = [&] { return lockstep ? next_tick >= ctx.ticks : realtime_done; };
  const auto service = [&] {
    msg::ManipulatorState st{};
    transport::SampleInfo info;
    while (state_in.take(st, info) > 0) {
      if (!info.valid_data) continue;
      if (st.manipulator >= n) {
        ++rejected.unknown_manipulator;
        continue;
      }
      if (!std::isfinite(st.position_m) || !std::isfinite(st.velocity_m_s) ||
          !std::isfinite(st.fhat_ext_N)) {
        ++rejected.non_finite;
        continue;
      }
      if (st.tick >= ctx.ticks) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      if (!lockstep) {
        if (!server->accept(st.manipulator, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N,
                            st.sensor_publish_ns, monotonic_ns())) {
          ++rejected.stale_or_duplicate;
          continue;
        }
        started = true;
        continue;
      }
      Latest& l = latest[st.manipulator];
      if (st.tick < next_tick || (l.valid && st.tick <= l.tick)) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      l = {true, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N, st.sensor_publish_ns};
      started = true;
    }

    if (lockstep) {
      // Exactly the next tick, from every node.
      bool all = true;
      for (std::size_t i = 0; i < n; ++i) all = all && latest[i].valid && latest[i].tick == next_tick;
      if (all) compute_lockstep(next_tick);
    } else {
      serve_pending();
    }
    if (run_finished()) sync.wake();
  };
  std::optional<transport::DataListener> on_state;
  on_state.emplace(state_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  service();  // what arrived before the listener was installed
  while (!run_finished()) {
    if (transport::ShutdownSignal::requested()) {
      exit_code = launch::kExitInterrupted;
      break;
    }
    const RunWatch::Verdict verdict = watch.check(next_tick, rejected.total(), started);
    if (verdict == RunWatch::Verdict::plants_finished) break;
    if (verdict == RunWatch::Verdict::stalled) {
      ctx.log->error("no progress for {} s waiting for the node states of tick {}: giving up",
                     watch.stall_limit_s(started), next_tick);
      exit_code = launch::kExitFailure;
      break;
    }
    sync.sleep_towards(lk, 0, 0);
  }
  sync.stop(lk);
  on_state.reset();
  status_queue.close();
  if (lockstep) (void)status_out.wait_for_acks(std::chrono::seconds(5));

  peers.announce(exit_code == launch::kExitOk ? PeerState::done : PeerState::failed, next_tick,
                 rejected.total());
  if (lockstep) {
    for (const auto& w : accel_out) (void)w.wait_for_acks(std::chrono::seconds(2));
  }
  nlohmann::json report{{"ticks", next_tick},
                        {"rejected", rejected.to_json()},
                        {"rejected_samples", rejected.total()},
                        {"exit_code", exit_code}};
  if (lockstep) {
    ctx.log->info("{} ticks computed, {} samples rejected", next_tick, rejected.total());
  } else {
    // What each node's commands saw of the other nodes: the age of the
    // oldest other state, by arrival time.
    nlohmann::json ages = nlohmann::json::object();
    std::string line;
    for (std::size_t i = 0; i < n && n > 1; ++i) {
      const Histogram& h = server->other_age_us(i);
      ages[s.manipulators[i].id] = {{"samples", h.count()},
                                    {"p50_us", h.percentile(0.50)},
                                    {"p99_us", h.percentile(0.99)},
                                    {"max_us", static_cast<double>(h.max())}};
      line += fmt::format("; {}: others' state age p50 {:.0f} us, p99 {:.0f} us, max {} us",
                          s.manipulators[i].id, h.percentile(0.50), h.percentile(0.99), h.max());
    }
    report["serves"] = serves;
    report["stale_state_ticks"] = server->stale_serves();
    report["hold_episodes"] = server->hold_episodes();
    report["other_state_age_us"] = ages;
    ctx.log->info("{} commands computed, {} with another node's state older than a period, {} samples "
                  "rejected{}",
                  serves, server->stale_serves(), rejected.total(), line);
  }
  write_report(ctx, "function_coordinator", report);
  return exit_code;
}

}  // namespace teleop::process
