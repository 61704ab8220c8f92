// The service skeleton every process adapter shares (node, coordinator,
// plant in lockstep): the main thread's loop — Ctrl-C, heartbeats, the end of
// the run when the plants finish, the stall check, the realtime fallbacks,
// logging the per-sample path's events — and the end of a run: the final
// heartbeat and the report. The per-sample work runs in DDS listeners
// through LoopSync; the loop classes (node_loop.hpp, …) hold the state.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "teleop/process/events.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/wire.hpp"
#include "teleop/record/recording_queue.hpp"

namespace teleop::process {

// One line per event, as the main thread logs it.
std::string describe(const Event& e, const scenario::Scenario& s);

// Main thread: logs what a loop's EventLog holds, each kind at most
// kPerSecond lines a second; what it leaves out is counted and said with the
// next line of that kind, and at the end (flush).
class EventLogger {
 public:
  static constexpr int kPerSecond = 5;
  EventLogger(Context& ctx, EventLog& events) : ctx_(ctx), events_(events) {}
  void drain(std::int64_t now_ns);
  void flush();

 private:
  Context& ctx_;
  EventLog& events_;
  std::uint64_t lost_said_ = 0;
  std::array<std::int64_t, kEventKinds> window_start_{};
  std::array<int, kEventKinds> in_window_{};
  std::array<std::uint64_t, kEventKinds> suppressed_{};
};

// What the main thread's loop asks of a process loop.
struct MainLoopHooks {
  std::function<bool()> finished;
  std::function<std::uint64_t()> tick;       // progress, for heartbeats and messages
  std::function<bool()> started;             // an input has been accepted
  std::function<std::string()> waiting_for;  // for the stall message
  // Realtime fallbacks due now; returns the next deadline (0: none).
  std::function<std::int64_t(std::int64_t now_ns)> timed;
  std::int64_t period_ns = 0;  // realtime: the main thread wakes once a period
};

// Runs the main thread until hooks.finished(), Ctrl-C (exit 130), the end
// of every plant (realtime), or a stall (exit 1). Holds `lk` except while
// asleep. Returns the exit code.
int run_main_loop(Context& ctx, RunWatch& watch, LoopSync& sync, LoopSync::Lock& lk,
                  EventLogger& events, const RejectCounts& rejected, const MainLoopHooks& hooks);

// The PlantTruth stream to the recorder of a site's clock (plant_sim, a
// node with a polled drive): written from its own thread (RecordingQueue),
// in batches of kRecordingBatch ticks of each manipulator. Lockstep records
// every tick (waits for room); realtime never waits for the recorder (a
// full queue drops the sample, counted).
class TruthStream {
 public:
  TruthStream(const Context& ctx, transport::Writer<msg::PlantTruth>& out,
              std::size_t manipulators);
  void push(const msg::PlantTruth& truth) noexcept {
    if (lockstep_) {
      queue_.push(truth);
    } else {
      (void)queue_.try_push(truth);
    }
  }
  // Writes out what is queued and stops the thread.
  void close() { queue_.close(); }
  std::uint64_t dropped() const noexcept { return queue_.dropped(); }

 private:
  bool lockstep_;
  record::RecordingQueue<msg::PlantTruth> queue_;
};

// Writes a control sample: in lockstep stamped with its tick's simulated
// time (Context::tick_stamp_ns), in realtime now; a failed write becomes a
// write_failed event of `stream`.
template <typename Sample>
void write_stamped(const Context& ctx, const transport::Writer<Sample>& w, const Sample& s,
                   StreamId stream, EventLog& events) {
  const transport::Status st =
      ctx.options.mode == Mode::lockstep ? w.write(s, ctx.tick_stamp_ns(s.tick)) : w.write(s);
  if (!st) {
    events.push({.kind = EventKind::write_failed,
                 .tick = s.tick,
                 .who = static_cast<std::uint32_t>(stream),
                 .code = st.code()});
  }
}

// What a site's clock (plant_sim, a node with a polled drive) counted in a
// realtime run, for its report.
struct ClockFigures {
  std::int64_t t0_ns = 0;  // tick 0's release on CLOCK_MONOTONIC
  std::uint64_t ticks = 0;
  std::uint64_t missed = 0;
  std::uint64_t missed_on_time = 0;  // … of ticks released on time
  std::uint64_t overruns = 0;        // released more than half a period late
  std::uint64_t skipped = 0;         // woke after the tick's deadline
  std::uint64_t recording_dropped = 0;
  const std::vector<std::uint64_t>* first_misses = nullptr;
  const Histogram* latency_ns = nullptr;
  const char* latency_is = "latency";  // what the latency measures, for the log line
};
// The report keys every clock writes (deadline_miss_fraction, the latency
// percentiles, …; docs/performance.md), and the log line.
nlohmann::json clock_report(const Context& ctx, const ClockFigures& f);

// The end of a run: the final heartbeat (done or failed, with the tick and
// rejected count) and the report with the keys every process writes.
void end_run(Context& ctx, Peers& peers, const std::string& process_name, int exit_code,
             std::uint64_t ticks, const RejectCounts& rejected, nlohmann::json report);

}  // namespace teleop::process
