#include <array>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/process/recording_queue.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/runtime/cli.hpp"
#include "teleop/runtime/system.hpp"

namespace teleop::process {

int run_coordinator(Context& ctx, std::uint32_t instance, bool standby) {
  const runtime::Scenario& s = ctx.scenario;
  const std::size_t n = s.manipulators.size();
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  control::FunctionCoordinator coordinator = runtime::make_coordinator(s);
  control::CoordinatorOutput out = coordinator.make_output();

  Topics topics(ctx);
  transport::Reader<msg::ManipulatorState> state_in(ctx.subscriber, topics.state);
  transport::Qos accel_qos = topics.accel.qos();
  if (ctx.options.mode == Mode::realtime) {
    accel_qos.exclusive_ownership(standby ? kStandbyStrength : kPrimaryStrength);
  }
  transport::Writer<msg::AccelerationCommand> accel_out(ctx.publisher, topics.accel, accel_qos);
  transport::Writer<msg::FunctionStatus> status_out(ctx.publisher, topics.function_status);
  Peers peers(ctx, Role::coordinator, instance);

  const auto needed = static_cast<std::uint32_t>(n);
  const StartupResult waited = wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return state_in.matched().current_count >= needed &&
               accel_out.matched().current_count >= needed &&
               (!ctx.options.expect_recorder || status_out.matched().current_count >= 1);
      },
      [&] {
        return fmt::format("{} nodes to match (state writers {}, command readers {}){}", n,
                           state_in.matched().current_count, accel_out.matched().current_count,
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
  RecordingQueue<msg::FunctionStatus> status_queue(
      8192, [&](const msg::FunctionStatus& f) { (void)status_out.write_deferred(f, ctx.tick_stamp_ns(f.tick)); },
      [&] { status_out.flush(); }, kRecordingBatch);

  struct Latest {
    bool valid = false;
    std::uint64_t tick = 0;
    double x = 0, v = 0, f = 0;
    std::int64_t sensor_ns = 0;
    std::int64_t arrived_ns = 0;
    bool used = false;  // realtime: already part of a computation
  };
  std::array<Latest, control::kMaxManipulators> latest{};
  RejectCounts rejected;
  std::uint64_t next_tick = 0;     // lowest tick not yet computed
  std::uint64_t stale_steps = 0;   // realtime: computed with a manipulator's older state
  std::int64_t first_arrival = 0;  // realtime: when the first state of next_tick came
  const std::int64_t gather_ns = ctx.period_ns / 2;
  const int ni = static_cast<int>(n);
  control::Vec x(ni), v(ni), f(ni);
  RunWatch watch(ctx, peers);
  bool started = false;  // a node state has been accepted
  int exit_code = runtime::kExitOk;

  // Realtime watchdog on the node states: a state older than hold_after_s
  // puts the system in HOLD (commands carry mode 1); when every state is
  // fresh again the functions re-engage without a step.
  bool holding = false;
  std::uint64_t hold_episodes = 0;
  bool computed_any = false;
  bool realtime_done = false;
  const auto compute = [&](std::uint64_t tick) {
    if (!computed_any && tick > 0) {
      // Joining a running system (a restart): take over from where the
      // functions are, without a step.
      coordinator.begin_reengage(s.safety.reengage_rate_m_per_s);
      ctx.log->warn("joining a running system at tick {}: re-engaging", tick);
    }
    computed_any = true;
    if (!lockstep && s.safety.watchdog) {
      // Age by arrival time, not tick difference: sites whose plants tick
      // with an offset are not stale.
      const std::int64_t now_ns = monotonic_ns();
      std::int64_t worst_ns = 0;
      std::size_t who = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::int64_t age = now_ns - latest[i].arrived_ns;
        if (age > worst_ns) {
          worst_ns = age;
          who = i;
        }
      }
      const std::uint64_t worst = static_cast<std::uint64_t>(worst_ns / ctx.period_ns);
      const bool stale = static_cast<double>(worst_ns) > s.safety.hold_after_s * 1e9;
      if (stale && !holding) {
        holding = true;
        ++hold_episodes;
        ctx.log->warn("tick {}: state of {} is {} ticks old: system HOLD", tick,
                      s.manipulators[who].id, worst);
      } else if (!stale && holding) {
        holding = false;
        coordinator.begin_reengage(s.safety.reengage_rate_m_per_s);
        ctx.log->warn("tick {}: every node fresh again: re-engaging", tick);
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const int ii = static_cast<int>(i);
      x(ii) = latest[i].x;
      v(ii) = latest[i].v;
      f(ii) = latest[i].f;
    }
    coordinator.step(static_cast<double>(tick) * s.period_s, x, v, f, out);
    for (std::size_t i = 0; i < n; ++i) {
      msg::AccelerationCommand cmd{};
      cmd.manipulator = static_cast<std::uint8_t>(i);
      // Each node gets the command for the state it sent (sites may tick
      // with an offset in realtime; in lockstep all ticks are equal).
      cmd.tick = lockstep ? tick : latest[i].tick;
      cmd.accel_m_s2 = out.a(static_cast<int>(i));
      cmd.mode = holding ? 1 : 0;
      cmd.limit_flags = out.force_limited ? control::limit_force : 0u;
      cmd.coordinator_id = instance;
      cmd.sensor_publish_ns = latest[i].sensor_ns;
      const transport::Status st = lockstep ? accel_out.write_deferred(cmd, ctx.tick_stamp_ns(tick))
                                            : accel_out.write_deferred(cmd);
      if (!st) ctx.log->warn("command write for tick {} failed: {}", tick, st.text());
    }
    accel_out.flush();
    msg::FunctionStatus fs{};
    fs.coordinator_id = instance;
    fs.tick = tick;
    fs.n = static_cast<std::uint8_t>(n);
    for (std::size_t j = 0; j < n; ++j) {
      const int jj = static_cast<int>(j);
      fs.eps[j] = out.eps(jj);
      fs.eps_rate[j] = out.eps_rate(jj);
      fs.v[j] = out.v(jj);
    }
    fs.eps_x = out.eps_x;
    fs.eps_f = out.eps_f;
    if (lockstep) {
      status_queue.push(fs);
    } else {
      (void)status_queue.try_push(fs);
    }
    next_tick = tick + 1;
    first_arrival = 0;
    for (std::size_t i = 0; i < n; ++i) latest[i].used = true;
    watch.progress();
  };

  // Per-sample work, on the DDS receive thread (see LoopSync); the main
  // thread below does the timed work.
  LoopSync sync;
  const std::int64_t slack_ns = ctx.period_ns / 10;
  const auto run_finished = [&] { return lockstep ? next_tick >= ctx.ticks : realtime_done; };
  std::int64_t gather_end = 0;  // realtime: when to compute with a missing state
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
      Latest& l = latest[st.manipulator];
      if ((lockstep && st.tick < next_tick) || (l.valid && st.tick <= l.tick) || st.tick >= ctx.ticks) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      l = {true, st.tick, st.position_m, st.velocity_m_s, st.fhat_ext_N, st.sensor_publish_ns,
           monotonic_ns(), false};
      if (!first_arrival) first_arrival = monotonic_ns();
      started = true;
    }

    bool all_valid = true, all_new = true, any_new = false;
    std::uint64_t newest = 0, oldest = UINT64_MAX;
    for (std::size_t i = 0; i < n; ++i) {
      all_valid = all_valid && latest[i].valid;
      all_new = all_new && latest[i].valid && !latest[i].used;
      any_new = any_new || (latest[i].valid && !latest[i].used);
      newest = std::max(newest, latest[i].tick);
      oldest = std::min(oldest, latest[i].tick);
    }
    if (all_valid) {
      if (lockstep) {
        // Exactly the next tick, from every node.
        if (oldest == newest && newest == next_tick) compute(newest);
      } else if (all_new) {
        compute(newest);
      } else if (any_new && first_arrival && monotonic_ns() >= first_arrival + gather_ns) {
        ++stale_steps;  // a node's state did not come within half a period
        compute(newest);
      }
      if (!lockstep) {
        bool all_last = true;
        for (std::size_t i = 0; i < n; ++i) all_last = all_last && latest[i].tick + 1 >= ctx.ticks;
        if (all_last) realtime_done = true;
      }
    }
    // Realtime: some states of this round are in, others not yet: compute
    // without them at the end of the gathering (never before every node has
    // sent a first state).
    gather_end = !lockstep && all_valid && first_arrival ? first_arrival + gather_ns : 0;
    if (gather_end) sync.need_by(gather_end, slack_ns);
    if (run_finished()) sync.wake();
  };
  std::optional<transport::DataListener> on_state;
  on_state.emplace(state_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  service();  // what arrived before the listener was installed
  while (!run_finished()) {
    if (transport::ShutdownSignal::requested()) {
      exit_code = runtime::kExitInterrupted;
      break;
    }
    const RunWatch::Verdict verdict = watch.check(next_tick, rejected.total(), started);
    if (verdict == RunWatch::Verdict::plants_finished) break;
    if (verdict == RunWatch::Verdict::stalled) {
      ctx.log->error("no progress for {} s waiting for the node states of tick {}: giving up",
                     watch.stall_limit_s(started), next_tick);
      exit_code = runtime::kExitFailure;
      break;
    }
    // Realtime: a state missing after half a period: compute without it.
    if (gather_end && monotonic_ns() >= gather_end) service();
    sync.sleep_towards(lk, gather_end, lockstep ? 0 : ctx.period_ns);
  }
  sync.stop(lk);
  on_state.reset();
  status_queue.close();
  if (lockstep) (void)status_out.wait_for_acks(std::chrono::seconds(5));

  peers.announce(exit_code == runtime::kExitOk ? PeerState::done : PeerState::failed, next_tick,
                 rejected.total());
  if (lockstep) (void)accel_out.wait_for_acks(std::chrono::seconds(2));
  ctx.log->info("{} ticks computed, {} with a stale node state, {} samples rejected", next_tick,
                stale_steps, rejected.total());
  write_report(ctx, "function_coordinator",
               {{"ticks", next_tick},
                {"stale_state_ticks", stale_steps},
                {"hold_episodes", hold_episodes},
                {"rejected", rejected.to_json()},
                {"rejected_samples", rejected.total()},
                {"exit_code", exit_code}});
  return exit_code;
}

}  // namespace teleop::process
