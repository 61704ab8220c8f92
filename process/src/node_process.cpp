#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "teleop/control/node_controller.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/scenario/builders.hpp"

namespace teleop::process {

std::size_t select_manipulator(const scenario::Scenario& s, const std::string& id,
                               scenario::Role role) {
  if (!id.empty()) {
    const auto index = s.find(id);
    if (!index) {
      std::string have;
      for (const auto& m : s.manipulators) have += (have.empty() ? "" : ", ") + m.id;
      throw std::invalid_argument("--manipulator: no manipulator with id '" + id +
                                  "' in the scenario (have: " + have + ")");
    }
    return *index;
  }
  std::optional<std::size_t> found;
  for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
    if (s.manipulators[i].role != role) continue;
    if (found) {
      throw std::invalid_argument(
          "the scenario has several manipulators with this role: choose one with --manipulator");
    }
    found = i;
  }
  if (!found) throw std::invalid_argument("the scenario has no manipulator with this role");
  return *found;
}

namespace {

bool finite(const msg::SensorSample& s) {
  return std::isfinite(s.position_m) && std::isfinite(s.applied_current_A);
}
bool finite(const msg::AccelerationCommand& c) { return std::isfinite(c.accel_m_s2); }

}  // namespace

int run_node(Context& ctx, std::size_t manipulator) {
  const scenario::Scenario& s = ctx.scenario;
  const std::size_t n = s.manipulators.size();
  const auto me = static_cast<std::uint8_t>(manipulator);
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  const Role role =
      s.manipulators[manipulator].role == scenario::Role::master ? Role::master_node : Role::slave_node;

  control::NodeController node(scenario::node_config(s, manipulator));
  control::NodeSafety safety(scenario::node_safety_config(s, manipulator));
  // The largest acceleration the scenario's coordinator can send this
  // manipulator: Σ_j |T⁻¹_ij| · limit_j (plus rounding room).
  const double max_command_accel = scenario::max_command_accel(s, manipulator) * (1.0 + 1e-9);
  if (!s.safety.watchdog) ctx.log->warn("safety.watchdog is off: this node will not HOLD or go SAFE on a lost coordinator");
  if (!s.safety.limits) ctx.log->warn("safety.limits is off: no workspace or velocity limit");
  Topics topics(ctx);
  // Sensor samples, commands and actuations of this manipulator only (its
  // partition); the state goes to the coordinator in the system's.
  const transport::Subscriber mine_in = ctx.subscriber_for({manipulator});
  const transport::Publisher mine_out = ctx.publisher_for({manipulator});
  transport::Reader<msg::SensorSample> sensor_in(mine_in, topics.sensor);
  transport::Reader<msg::AccelerationCommand> accel_in(mine_in, topics.accel);
  transport::Writer<msg::ManipulatorState> state_out(ctx.publisher, topics.state);
  transport::Writer<msg::ActuationCommand> actuation_out(mine_out, topics.actuation);
  Peers peers(ctx, role, static_cast<std::uint32_t>(manipulator));

  const StartupResult waited = wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return sensor_in.matched().current_count >= 1 && accel_in.matched().current_count >= 1 &&
               state_out.matched().current_count >= 1 &&
               actuation_out.matched().current_count >= 1;
      },
      [&] {
        return fmt::format("matching peers (sensor writers {}, command writers {}, state readers {}, "
                           "actuation readers {}); is every process started with the same "
                           "--domain, --system-id and --mode?",
                           sensor_in.matched().current_count, accel_in.matched().current_count,
                           state_out.matched().current_count, actuation_out.matched().current_count);
      });
  if (!waited.ready()) return waited.exit_code;
  peers.announce(PeerState::ready);
  ctx.log->info("manipulator {} ({}) ready", s.manipulators[manipulator].id, manipulator);

  RejectCounts rejected;
  std::uint64_t no_fresh_command = 0;
  std::uint64_t ticks_done = 0;
  // The tick whose command we wait for (after its state was published).
  std::optional<std::uint64_t> pending;
  std::int64_t pending_deadline = 0;
  std::int64_t pending_sensor_ns = 0;
  std::uint64_t next_sensor_tick = 0;  // lowest tick still acceptable
  msg::AccelerationCommand newest_cmd{};
  bool have_cmd = false;
  control::NodeEstimate est;
  // Realtime: wait for the fresh command at most this long after the sensor
  // sample, then act on the newest one we have.
  const std::int64_t command_wait_ns = ctx.period_ns * 6 / 10;
  RunWatch watch(ctx, peers);
  bool started = false;  // a sensor sample has been accepted
  std::int64_t sensor_age_sum_ns = 0, cmd_age_sum_ns = 0;
  std::uint64_t sensor_age_count = 0, cmd_age_count = 0;
  int exit_code = launch::kExitOk;

  std::optional<std::uint64_t> first_sensed;
  std::optional<std::uint64_t> last_observed;  // tick of the last observed sensor sample
  control::NodeMode last_mode = control::NodeMode::active;
  const auto actuate = [&](bool fresh) {
    const std::uint64_t k = *pending;
    // Command age in ticks of the run's period; without any command yet,
    // the time since the first sensor sample.
    const std::uint64_t age_ticks =
        have_cmd ? k - newest_cmd.tick : k - first_sensed.value_or(k) + 1;
    const double age_s = static_cast<double>(age_ticks) * s.period_s;
    const scenario::NodeActuation act = scenario::actuate_node(
        node, safety, static_cast<double>(k) * s.period_s, age_s, have_cmd && newest_cmd.mode == 1,
        have_cmd ? newest_cmd.accel_m_s2 : 0.0, have_cmd ? newest_cmd.limit_flags : 0u, est);
    if (act.mode != last_mode) {
      ctx.log->warn("tick {}: {} -> {} (command age {:.1f} ms{})", k, control::to_string(last_mode),
                    control::to_string(act.mode), age_s * 1e3,
                    have_cmd && newest_cmd.mode == 1 ? ", coordinator requests HOLD" : "");
      last_mode = act.mode;
    }
    msg::ActuationCommand out{};
    out.manipulator = me;
    out.tick = k;
    out.current_A = act.current_A;
    out.mode = static_cast<std::uint8_t>(act.mode);
    out.limit_flags = act.limits;
    out.fresh_command = fresh;
    out.command_tick = have_cmd ? newest_cmd.tick : 0;
    out.accel_m_s2 = act.accel_m_s2;
    out.fhat_ext_N = est.fhat_ext_N;
    out.fhat_dis_N = est.fhat_dis_N;
    out.sensor_publish_ns = pending_sensor_ns;
    const transport::Status st =
        lockstep ? actuation_out.write(out, ctx.tick_stamp_ns(k)) : actuation_out.write(out);
    if (!st) ctx.log->warn("actuation write for tick {} failed: {}", k, st.text());
    if (!fresh) ++no_fresh_command;
    ++ticks_done;
    next_sensor_tick = k + 1;
    pending.reset();
    watch.progress();
  };

  // Per-sample work, on the DDS receive thread (see LoopSync); the main
  // thread below does the timed work.
  LoopSync sync;
  const std::int64_t slack_ns = ctx.period_ns / 10;
  const auto service = [&] {
    // Sensor samples: in lockstep exactly the next tick; in realtime the
    // newest one (older ones are stale).
    msg::SensorSample sample{};
    transport::SampleInfo info;
    while (sensor_in.take(sample, info) > 0) {
      if (!info.valid_data) continue;
      if (sample.manipulator >= n) {
        ++rejected.unknown_manipulator;
        continue;
      }
      if (sample.manipulator != me) continue;
      if (!finite(sample)) {
        ++rejected.non_finite;
        continue;
      }
      if (sample.tick < next_sensor_tick || (pending && sample.tick <= *pending) ||
          sample.tick >= ctx.ticks) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      if (pending) {
        // Realtime: a newer sample arrived before the command; act now on
        // what we have for the old tick, then take the new one.
        actuate(false);
      }
      sensor_age_sum_ns += monotonic_ns() - sample.publish_ns;
      ++sensor_age_count;
      if (!first_sensed && sample.tick > 0) {
        // Joining a running system (a restart): start the observers from
        // the present state, and HOLD until fresh commands blend in.
        node.start_at(sample.position_m, sample.applied_current_A);
        safety.start_in_hold(sample.position_m);
        ctx.log->warn("joining a running system at tick {}: starting in HOLD", sample.tick);
      }
      const std::uint64_t elapsed = last_observed ? sample.tick - *last_observed : 1;
      est = node.observe(sample.position_m, sample.applied_current_A, elapsed);
      last_observed = sample.tick;
      msg::ManipulatorState st{};
      st.manipulator = me;
      st.tick = sample.tick;
      st.position_m = est.x_m;
      st.velocity_m_s = est.v_m_s;
      st.fhat_ext_N = est.fhat_ext_N;
      st.fhat_dis_N = est.fhat_dis_N;
      st.mode = static_cast<std::uint8_t>(safety.mode());
      st.sensor_publish_ns = sample.publish_ns;
      const transport::Status ws_st =
          lockstep ? state_out.write(st, ctx.tick_stamp_ns(sample.tick)) : state_out.write(st);
      if (!ws_st) ctx.log->warn("state write for tick {} failed: {}", sample.tick, ws_st.text());
      pending = sample.tick;
      if (!first_sensed) first_sensed = sample.tick;
      started = true;
      pending_sensor_ns = sample.publish_ns;
      pending_deadline = monotonic_ns() + command_wait_ns;
      watch.progress();
    }

    msg::AccelerationCommand cmd{};
    while (accel_in.take(cmd, info) > 0) {
      if (!info.valid_data) continue;
      if (cmd.manipulator >= n) {
        ++rejected.unknown_manipulator;
        continue;
      }
      if (cmd.manipulator != me) continue;
      if (!finite(cmd)) {
        ++rejected.non_finite;
        continue;
      }
      if (std::abs(cmd.accel_m_s2) > max_command_accel) {
        ++rejected.implausible;  // more than the coordinator can ever ask for
        continue;
      }
      if (have_cmd && cmd.tick <= newest_cmd.tick) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      // A command must be for a tick this node has sensed (none yet: none).
      const bool sensed = pending ? cmd.tick <= *pending
                                  : (next_sensor_tick > 0 && cmd.tick < next_sensor_tick);
      if (!sensed || cmd.tick >= ctx.ticks) {
        ++rejected.stale_or_duplicate;
        continue;
      }
      newest_cmd = cmd;
      have_cmd = true;
      if (pending && cmd.tick == *pending) {
        cmd_age_sum_ns += monotonic_ns() - pending_sensor_ns;
        ++cmd_age_count;
        actuate(true);
      }
    }
    if (pending && !lockstep) {
      if (monotonic_ns() >= pending_deadline) {
        actuate(false);
      } else {
        sync.need_by(pending_deadline, slack_ns);
      }
    }
    if (ticks_done >= ctx.ticks && !pending) sync.wake();
  };
  std::optional<transport::DataListener> on_sensor, on_command;
  on_sensor.emplace(sensor_in.node(), sync.locked(service));
  on_command.emplace(accel_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  service();  // what arrived before the listeners were installed
  while (ticks_done < ctx.ticks || pending) {
    if (transport::ShutdownSignal::requested()) {
      exit_code = launch::kExitInterrupted;
      break;
    }
    const RunWatch::Verdict verdict = watch.check(ticks_done, rejected.total(), started);
    if (verdict == RunWatch::Verdict::plants_finished) break;
    if (verdict == RunWatch::Verdict::stalled) {
      ctx.log->error("no progress for {} s at tick {} (waiting for {}): giving up",
                     watch.stall_limit_s(started), next_sensor_tick,
                     pending ? "an acceleration command" : "a sensor sample");
      exit_code = launch::kExitFailure;
      break;
    }
    // Realtime: no fresh command within the wait: act on the newest one.
    if (pending && !lockstep && monotonic_ns() >= pending_deadline) actuate(false);
    sync.sleep_towards(lk, pending && !lockstep ? pending_deadline : 0, lockstep ? 0 : ctx.period_ns);
  }
  sync.stop(lk);
  on_sensor.reset();
  on_command.reset();

  if (exit_code != launch::kExitOk) {
    // Leaving abnormally (signal, stall): tell the drive to hold zero
    // current now instead of waiting for its own watchdog.
    msg::ActuationCommand safe{};
    safe.manipulator = me;
    safe.tick = next_sensor_tick;
    safe.current_A = 0.0;
    safe.mode = static_cast<std::uint8_t>(control::NodeMode::safe);
    (void)(lockstep ? actuation_out.write(safe, ctx.tick_stamp_ns(next_sensor_tick))
                    : actuation_out.write(safe));
    (void)actuation_out.wait_for_acks(std::chrono::milliseconds(200));
    ctx.log->warn("sent SAFE (zero current) to the drive");
  }
  peers.announce(exit_code == launch::kExitOk ? PeerState::done : PeerState::failed, ticks_done,
                 rejected.total());
  if (lockstep) (void)actuation_out.wait_for_acks(std::chrono::seconds(2));
  ctx.log->info("{} ticks, {} without a fresh command, {} samples rejected", ticks_done,
                no_fresh_command, rejected.total());
  write_report(ctx, to_string(role),
               {{"ticks", ticks_done},
                {"no_fresh_command_ticks", no_fresh_command},
                {"sensor_age_mean_us", sensor_age_count ? 1e-3 * static_cast<double>(sensor_age_sum_ns) / static_cast<double>(sensor_age_count) : 0.0},
                {"command_age_mean_us", cmd_age_count ? 1e-3 * static_cast<double>(cmd_age_sum_ns) / static_cast<double>(cmd_age_count) : 0.0},
                {"rejected", rejected.to_json()},
                {"rejected_samples", rejected.total()},
                {"manipulator", s.manipulators[manipulator].id},
                {"exit_code", exit_code}});
  return exit_code;
}

}  // namespace teleop::process
