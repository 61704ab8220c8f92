#include "teleop/process/service.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "teleop/control/node_safety.hpp"
#include "teleop/drive/drive.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/launch/cli.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::process {

const char* to_string(StreamId stream) noexcept {
  switch (stream) {
    case StreamId::sensor: return "sensor";
    case StreamId::state: return "state";
    case StreamId::command: return "command";
    case StreamId::actuation: return "actuation";
  }
  return "?";
}

namespace {
const char* mode_name(std::uint8_t m) noexcept {
  return control::to_string(static_cast<control::NodeMode>(m));
}
std::string id_of(const scenario::Scenario& s, std::uint32_t i) {
  return i < s.manipulators.size() ? s.manipulators[i].id : std::to_string(i);
}
}  // namespace

std::string describe(const Event& e, const scenario::Scenario& s) {
  switch (e.kind) {
    case EventKind::mode_change:
      return fmt::format("tick {}: {} -> {} (command age {:.1f} ms{})", e.tick, mode_name(e.from),
                         mode_name(e.to), e.value * 1e3,
                         e.flag ? ", coordinator requests HOLD" : "");
    case EventKind::joined_in_hold:
      return fmt::format("joining a running system at tick {}: starting in HOLD", e.tick);
    case EventKind::joined_reengaging:
      return fmt::format("joining a running system at tick {}: re-engaging", e.tick);
    case EventKind::hold_began:
      return fmt::format("tick {}: state of {} is {:.1f} ms old: system HOLD", e.tick,
                         id_of(s, e.who), e.value * 1e3);
    case EventKind::reengaged:
      return fmt::format("tick {}: every node fresh again: re-engaging", e.tick);
    case EventKind::went_safe:
      return fmt::format("tick {}: {} went SAFE: holding zero current", e.tick, id_of(s, e.who));
    case EventKind::write_failed:
      return fmt::format("{} write for tick {} failed: {}", to_string(static_cast<StreamId>(e.who)),
                         e.tick, transport::retcode_text(e.code));
    case EventKind::singular:
      return fmt::format(
          "tick {}: the function Jacobian J(q) is singular (or a map undefined): "
          "HOLD",
          e.tick);
    case EventKind::drive_fault:
      return fmt::format("tick {}: the drive reports a fault ({}): braking for the rest of the run",
                         e.tick, drive::describe_faults(static_cast<std::uint32_t>(e.code)));
    case EventKind::braking:
      return fmt::format("tick {}: no command for {:.1f} ms: braking", e.tick, e.value * 1e3);
    case EventKind::request:
      return e.flag ? fmt::format("operator request {} accepted for tick {}", e.who, e.tick)
                    : fmt::format("operator request {} rejected (the reply says why)", e.who);
  }
  return "?";
}

void EventLogger::drain(std::int64_t now_ns) {
  events_.drain([&](const Event& e) {
    const auto k = static_cast<std::size_t>(e.kind);
    if (now_ns - window_start_[k] >= 1'000'000'000) {
      window_start_[k] = now_ns;
      in_window_[k] = 0;
    }
    if (in_window_[k] >= kPerSecond) {
      ++suppressed_[k];
      return;
    }
    ++in_window_[k];
    if (suppressed_[k] > 0) {
      ctx_.log->warn("{} (and {} more like it not logged)", describe(e, ctx_.scenario),
                     suppressed_[k]);
      suppressed_[k] = 0;
    } else {
      ctx_.log->warn("{}", describe(e, ctx_.scenario));
    }
  });
  if (events_.lost() > lost_said_) {
    ctx_.log->warn("{} events not logged (the event log was full)", events_.lost() - lost_said_);
    lost_said_ = events_.lost();
  }
}

void EventLogger::flush() {
  drain(0);
  for (std::size_t k = 0; k < kEventKinds; ++k) {
    if (suppressed_[k] == 0) continue;
    ctx_.log->warn("{} more events of the kind above not logged (at most {} a second)",
                   suppressed_[k], kPerSecond);
    suppressed_[k] = 0;
  }
}

int run_main_loop(Context& ctx, RunWatch& watch, LoopSync& sync, LoopSync::Lock& lk,
                  EventLogger& events, const RejectCounts& rejected, const MainLoopHooks& hooks) {
  int exit_code = launch::kExitOk;
  while (!hooks.finished()) {
    events.drain(monotonic_ns());
    if (transport::ShutdownSignal::requested()) {
      exit_code = launch::kExitInterrupted;
      break;
    }
    const bool started = hooks.started();
    const RunWatch::Verdict verdict = watch.check(hooks.tick(), rejected.total(), started);
    if (verdict == RunWatch::Verdict::plants_finished) break;
    if (verdict == RunWatch::Verdict::stalled) {
      ctx.log->error("no progress for {} s at tick {} (waiting for {}): giving up",
                     watch.stall_limit_s(started), hooks.tick(), hooks.waiting_for());
      exit_code = launch::kExitFailure;
      break;
    }
    const std::int64_t deadline = hooks.timed ? hooks.timed(monotonic_ns()) : 0;
    sync.sleep_towards(lk, deadline, hooks.period_ns);
  }
  events.flush();
  return exit_code;
}

void end_run(Context& ctx, Peers& peers, const std::string& process_name, int exit_code,
             std::uint64_t ticks, const RejectCounts& rejected, nlohmann::json report) {
  peers.announce(exit_code == launch::kExitOk ? PeerState::done : PeerState::failed, ticks,
                 rejected.total());
  report["ticks"] = ticks;
  report["rejected"] = rejected.to_json();
  report["rejected_samples"] = rejected.total();
  report["exit_code"] = exit_code;
  report["clock_offsets"] = peers.clock_offsets_json();
  write_report(ctx, process_name, std::move(report));
}

TruthStream::TruthStream(const Context& ctx, transport::Writer<msg::PlantTruth>& out,
                         std::size_t manipulators)
    : lockstep_(ctx.options.mode == Mode::lockstep),
      queue_(
          8192,
          [&ctx, &out](const msg::PlantTruth& t) {
            (void)out.write_deferred(t, ctx.tick_stamp_ns(t.tick));
          },
          [&out] { out.flush(); }, kRecordingBatch * manipulators) {}

nlohmann::json clock_report(const Context& ctx, const ClockFigures& f) {
  const double ticks = std::max<double>(1.0, static_cast<double>(f.ticks));
  const Histogram& lat = *f.latency_ns;
  nlohmann::json r{
      {"deadline_miss_fraction", static_cast<double>(f.missed) / ticks},
      {"deadline_miss_on_time_fraction", static_cast<double>(f.missed_on_time) / ticks},
      {"deadline_missed_ticks", f.missed},
      // Where tick 0 fell in the period of CLOCK_MONOTONIC: two sites'
      // phases can be compared from their reports.
      {"clock_phase_us", static_cast<double>(f.t0_ns % ctx.period_ns) * 1e-3},
      {"clock_t0_ns", f.t0_ns},
      {"plant_overruns", f.overruns},
      {"skipped_ticks", f.skipped},
      {"recording_dropped", f.recording_dropped},
      {"first_missed_ticks", *f.first_misses},
      {"latency_samples", lat.count()},
      {"latency_p50_us", lat.percentile(0.50) * 1e-3},
      {"latency_p99_us", lat.percentile(0.99) * 1e-3},
      {"latency_max_us", static_cast<double>(lat.max()) * 1e-3}};
  ctx.log->info("deadline misses {} of {} ticks; {} p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us",
                f.missed, f.ticks, f.latency_is, r["latency_p50_us"].get<double>(),
                r["latency_p99_us"].get<double>(), r["latency_max_us"].get<double>());
  return r;
}

}  // namespace teleop::process
