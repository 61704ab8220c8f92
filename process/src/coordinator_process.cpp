#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "teleop/launch/cli.hpp"
#include "teleop/process/coordinator_loop.hpp"
#include "teleop/process/histogram.hpp"
#include "teleop/process/loop_sync.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/process/service.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/record/recording_queue.hpp"

namespace teleop::process {

namespace {

// The coordinator's DDS side: the states in, one command writer per node
// (each node's commands in its manipulator's partition: to that node only),
// and the recorded status.
struct CoordinatorIo {
  CoordinatorIo(Context& ctx, bool standby)
      : topics(ctx),
        state_in(ctx.subscriber, topics.state),
        status_out(ctx.publisher, topics.function_status) {
    // Operator requests are optional: under DDS Security an identity whose
    // permissions predate them (or do not grant them) runs without.
    try {
      request_in.emplace(ctx.subscriber, topics.control_request);
      reply_out.emplace(ctx.publisher, topics.control_reply);
    } catch (const std::exception& e) {
      request_in.reset();
      reply_out.reset();
      requests_off = e.what();
    }
    const std::size_t n = ctx.scenario.manipulators.size();
    transport::Qos accel_qos = topics.accel.qos();
    if (ctx.options.mode == Mode::realtime) {
      accel_qos.exclusive_ownership(standby ? kStandbyStrength : kPrimaryStrength);
    }
    accel_pub.reserve(n);
    accel_out.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      accel_pub.push_back(ctx.publisher_for({i}));
      accel_out.emplace_back(accel_pub.back(), topics.accel, accel_qos);
    }
  }
  std::uint32_t commands_matched() const {
    std::uint32_t matched = 0;
    for (const auto& w : accel_out) matched += w.matched().current_count >= 1 ? 1 : 0;
    return matched;
  }

  Topics topics;
  transport::Reader<msg::ManipulatorState> state_in;
  std::vector<transport::Publisher> accel_pub;
  std::vector<transport::Writer<msg::AccelerationCommand>> accel_out;
  transport::Writer<msg::FunctionStatus> status_out;
  // Operator requests (teleop_ctl) and the replies.
  std::optional<transport::Reader<msg::ControlRequest>> request_in;
  std::optional<transport::Writer<msg::ControlReply>> reply_out;
  std::string requests_off;  // why there are none
};

StartupResult wait_for_nodes(Context& ctx, Peers& peers, const CoordinatorIo& io) {
  const std::size_t n = ctx.scenario.manipulators.size();
  const auto needed = static_cast<std::uint32_t>(n);
  const bool recorder = ctx.options.expect_recorder;
  return wait_for(
      ctx, peers, ctx.options.startup_timeout_s,
      [&] {
        return io.state_in.matched().current_count >= needed && io.commands_matched() >= needed &&
               (!recorder || io.status_out.matched().current_count >= 1);
      },
      [&] {
        return fmt::format(
            "{} nodes to match (state writers {}, command readers {}){}", n,
            io.state_in.matched().current_count, io.commands_matched(),
            recorder && io.status_out.matched().current_count == 0 ? " and the recorder" : "");
      });
}

// The per-sample work (on the DDS receive thread, under LoopSync's lock).
class CoordinatorService {
 public:
  CoordinatorService(Context& ctx, CoordinatorIo& io, CoordinatorLoop& loop, LoopSync& sync,
                     RunWatch& watch, record::RecordingQueue<msg::FunctionStatus>& statuses)
      : ctx_(ctx), io_(io), loop_(loop), sync_(sync), watch_(watch), statuses_(statuses) {}

  void operator()() {
    msg::ManipulatorState st{};
    transport::SampleInfo info;
    while (io_.state_in.take(st, info) > 0) {
      if (info.valid_data) (void)loop_.on_state(st, monotonic_ns());
    }
    // Requests are taken before the tick is computed: one scheduled for
    // the next tick applies to it.
    msg::ControlRequest request{};
    while (io_.request_in && io_.request_in->take(request, info) > 0) {
      if (info.valid_data) (void)io_.reply_out->write(loop_.on_request(request));
    }
    const CoordinatorLoop::Out& out = loop_.serve(monotonic_ns());
    const bool lockstep = ctx_.options.mode == Mode::lockstep;
    for (std::size_t c = 0; c < out.command_count; ++c) {
      const msg::AccelerationCommand& cmd = out.commands[c];
      auto& w = io_.accel_out[cmd.manipulator];
      const transport::Status rc =
          lockstep ? w.write(cmd, ctx_.tick_stamp_ns(cmd.tick)) : w.write(cmd);
      if (!rc) {
        loop_.events().push({.kind = EventKind::write_failed,
                             .tick = cmd.tick,
                             .who = static_cast<std::uint32_t>(StreamId::command),
                             .code = rc.code()});
      }
    }
    for (std::size_t i = 0; i < out.status_count; ++i) {
      // Lockstep records every tick; realtime never waits for the recorder.
      if (lockstep) {
        statuses_.push(out.statuses[i]);
      } else {
        (void)statuses_.try_push(out.statuses[i]);
      }
    }
    if (out.command_count > 0) watch_.progress();
    if (loop_.finished()) sync_.wake();
  }

 private:
  Context& ctx_;
  CoordinatorIo& io_;
  CoordinatorLoop& loop_;
  LoopSync& sync_;
  RunWatch& watch_;
  record::RecordingQueue<msg::FunctionStatus>& statuses_;
};

// Realtime: what each node's commands saw of the other nodes (the age of
// the oldest other state, by arrival time), for the report and the log.
void report_ages(const Context& ctx, const PerNodeServer& server, std::uint64_t serves,
                 std::uint64_t rejected, nlohmann::json& report) {
  const scenario::Scenario& s = ctx.scenario;
  const std::size_t n = s.manipulators.size();
  nlohmann::json ages = nlohmann::json::object();
  std::string line;
  for (std::size_t i = 0; i < n && n > 1; ++i) {
    const Histogram& h = server.other_age_us(i);
    ages[s.manipulators[i].id] = {{"samples", h.count()},
                                  {"p50_us", h.percentile(0.50)},
                                  {"p99_us", h.percentile(0.99)},
                                  {"max_us", static_cast<double>(h.max())}};
    line += fmt::format("; {}: others' state age p50 {:.0f} us, p99 {:.0f} us, max {} us",
                        s.manipulators[i].id, h.percentile(0.50), h.percentile(0.99), h.max());
  }
  report["serves"] = serves;
  report["stale_state_ticks"] = server.stale_serves();
  report["hold_episodes"] = server.hold_episodes();
  report["other_state_age_us"] = ages;
  ctx.log->info(
      "{} commands computed, {} with another node's state older than a period, {} samples "
      "rejected{}",
      serves, server.stale_serves(), rejected, line);
}

}  // namespace

int run_coordinator(Context& ctx, std::uint32_t instance, bool standby) {
  const scenario::Scenario& s = ctx.scenario;
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  CoordinatorLoop loop(s, ctx.ticks, lockstep, instance);
  CoordinatorIo io(ctx, standby);
  Peers peers(ctx, Role::coordinator, instance);
  const StartupResult waited = wait_for_nodes(ctx, peers, io);
  if (!waited.ready()) return waited.exit_code;
  peers.announce(PeerState::ready);
  if (!io.requests_off.empty()) {
    ctx.log->warn("operator requests (teleop_ctl) off: {} (re-run make-pki.sh for the grants)",
                  io.requests_off);
  }
  ctx.log->info("function coordinator{} ready: {} functions over {} manipulators",
                standby ? " (hot standby)" : "", s.functions.size(), s.manipulators.size());

  // The recording stream is written from its own thread (see RecordingQueue),
  // in batches: one message per kRecordingBatch ticks.
  record::RecordingQueue<msg::FunctionStatus> status_queue(
      8192,
      [&](const msg::FunctionStatus& f) {
        (void)io.status_out.write_deferred(f, ctx.tick_stamp_ns(f.tick));
      },
      [&] { io.status_out.flush(); }, kRecordingBatch);
  RunWatch watch(ctx, peers);
  LoopSync sync;
  EventLogger events(ctx, loop.events());
  CoordinatorService service(ctx, io, loop, sync, watch, status_queue);
  std::optional<transport::DataListener> on_state;
  on_state.emplace(io.state_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  service();  // what arrived before the listener was installed
  const MainLoopHooks hooks{.finished = [&] { return loop.finished(); },
                            .tick = [&] { return loop.next_tick(); },
                            .started = [&] { return loop.started(); },
                            .waiting_for = [] { return std::string("the node states"); },
                            .timed = nullptr,
                            .period_ns = 0};
  const int exit_code = run_main_loop(ctx, watch, sync, lk, events, loop.rejected(), hooks);
  sync.stop(lk);
  on_state.reset();
  status_queue.close();
  if (lockstep) {
    (void)io.status_out.wait_for_acks(std::chrono::seconds(5));
    for (const auto& w : io.accel_out) (void)w.wait_for_acks(std::chrono::seconds(2));
    ctx.log->info("{} ticks computed, {} samples rejected", loop.next_tick(),
                  loop.rejected().total());
  }
  nlohmann::json report = nlohmann::json::object();
  if (loop.per_node())
    report_ages(ctx, loop.server(), loop.serves(), loop.rejected().total(), report);
  end_run(ctx, peers, "function_coordinator", exit_code, loop.next_tick(), loop.rejected(), report);
  return exit_code;
}

}  // namespace teleop::process
