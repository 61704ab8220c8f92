#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "teleop/process/loop_sync.hpp"
#include "teleop/process/node_loop.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/processes.hpp"
#include "teleop/process/service.hpp"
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

int node_main(int argc, char** argv, scenario::Role role) {
  const std::string role_name = role == scenario::Role::master ? "master" : "slave";
  std::string manipulator;
  std::string drive;
  std::vector<std::string> drive_args;
  return process_main(
      argc, argv, role_name + "_node",
      "Runs the local loop of the scenario's " + role_name + " manipulator (or --manipulator ID).",
      [&](CLI::App& app) {
        app.add_option("--manipulator", manipulator,
                       "manipulator id to drive (default: the scenario's " + role_name + ")");
        app.add_option("--drive", drive,
                       "the drive, instead of the scenario's manipulators[i].drive: dds "
                       "(plant_sim over DDS), local (simulated in this process, which then "
                       "owns the site's tick clock), or one this executable registers");
        app.add_option(
            "--drive-arg", drive_args,
            "KEY=VALUE for a registered drive (repeatable; the drive documents its keys)");
      },
      [&](Context& ctx) {
        const std::size_t i = select_manipulator(ctx.scenario, manipulator, role);
        if (!drive.empty()) {
          try {
            scenario::set_drive(ctx.scenario, i, drive);
            scenario::check_distributed(ctx.scenario, i);
          } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(std::string("--drive: ") + e.what());
          }
        }
        if (ctx.scenario.manipulators[i].drive == "dds") {
          if (!drive_args.empty()) {
            throw std::invalid_argument("--drive-arg: the dds drive takes no arguments");
          }
          return run_node(ctx, i);
        }
        return run_drive_node(ctx, i, drive_args);
      });
}

namespace {

// The node's DDS side: its readers and writers, and the writes of what the
// NodeLoop returns (write failures become events for the main thread).
struct NodeIo {
  NodeIo(Context& ctx, std::size_t manipulator)
      : topics(ctx),
        // Sensor samples, commands and actuations of this manipulator only
        // (its partition); the state goes to the coordinator in the system's.
        mine_in(ctx.subscriber_for({manipulator})),
        mine_out(ctx.publisher_for({manipulator})),
        sensor_in(mine_in, topics.sensor),
        accel_in(mine_in, topics.accel),
        state_out(ctx.publisher, topics.state),
        actuation_out(mine_out, topics.actuation) {}

  bool matched() const {
    return sensor_in.matched().current_count >= 1 && accel_in.matched().current_count >= 1 &&
           state_out.matched().current_count >= 1 && actuation_out.matched().current_count >= 1;
  }
  std::string unmatched() const {
    return fmt::format(
        "matching peers (sensor writers {}, command writers {}, state readers {}, "
        "actuation readers {}); is every process started with the same "
        "--domain, --system-id and --mode?",
        sensor_in.matched().current_count, accel_in.matched().current_count,
        state_out.matched().current_count, actuation_out.matched().current_count);
  }

  Topics topics;
  transport::Subscriber mine_in;
  transport::Publisher mine_out;
  transport::Reader<msg::SensorSample> sensor_in;
  transport::Reader<msg::AccelerationCommand> accel_in;
  transport::Writer<msg::ManipulatorState> state_out;
  transport::Writer<msg::ActuationCommand> actuation_out;
};

// The per-sample work (on the DDS receive thread, under LoopSync's lock).
class NodeService {
 public:
  NodeService(Context& ctx, NodeIo& io, NodeLoop& loop, LoopSync& sync, RunWatch& watch)
      : ctx_(ctx),
        io_(io),
        loop_(loop),
        sync_(sync),
        watch_(watch),
        slack_ns_(ctx.period_ns / 10) {}

  void operator()() {
    msg::SensorSample sample{};
    transport::SampleInfo info;
    while (io_.sensor_in.take(sample, info) > 0) {
      if (info.valid_data) write(loop_.on_sensor(sample, monotonic_ns()));
    }
    msg::AccelerationCommand cmd{};
    while (io_.accel_in.take(cmd, info) > 0) {
      if (info.valid_data) write(loop_.on_command(cmd, monotonic_ns()));
    }
    if (const std::int64_t due = loop_.deadline_ns(); due > 0) {
      if (monotonic_ns() >= due) {
        write(loop_.on_deadline(monotonic_ns()));
      } else {
        sync_.need_by(due, slack_ns_);
      }
    }
    if (loop_.finished()) sync_.wake();
  }

  void write(const NodeLoop::Out& out) {
    if (out.actuation)
      write_stamped(ctx_, io_.actuation_out, *out.actuation, StreamId::actuation, loop_.events());
    if (out.state) write_stamped(ctx_, io_.state_out, *out.state, StreamId::state, loop_.events());
    if (out.any()) watch_.progress();
  }

 private:
  Context& ctx_;
  NodeIo& io_;
  NodeLoop& loop_;
  LoopSync& sync_;
  RunWatch& watch_;
  std::int64_t slack_ns_;
};

}  // namespace

int run_node(Context& ctx, std::size_t manipulator) {
  const scenario::Scenario& s = ctx.scenario;
  const bool lockstep = ctx.options.mode == Mode::lockstep;
  const Role role = s.manipulators[manipulator].role == scenario::Role::master ? Role::master_node
                                                                               : Role::slave_node;
  NodeLoop loop(s, manipulator, ctx.ticks, lockstep);
  if (!s.safety.watchdog)
    ctx.log->warn(
        "safety.watchdog is off: this node will not HOLD or go SAFE on a lost coordinator");
  if (!s.safety.limits) ctx.log->warn("safety.limits is off: no workspace or velocity limit");
  NodeIo io(ctx, manipulator);
  Peers peers(ctx, role, static_cast<std::uint32_t>(manipulator));
  const StartupResult waited = wait_for(
      ctx, peers, ctx.options.startup_timeout_s, [&] { return io.matched(); },
      [&] { return io.unmatched(); });
  if (!waited.ready()) return waited.exit_code;
  peers.announce(PeerState::ready);
  ctx.log->info("manipulator {} ({}) ready", s.manipulators[manipulator].id, manipulator);

  RunWatch watch(ctx, peers);
  LoopSync sync;
  EventLogger events(ctx, loop.events());
  NodeService service(ctx, io, loop, sync, watch);
  std::optional<transport::DataListener> on_sensor, on_command;
  on_sensor.emplace(io.sensor_in.node(), sync.locked(service));
  on_command.emplace(io.accel_in.node(), sync.locked(service));

  LoopSync::Lock lk = sync.lock();
  service();  // what arrived before the listeners were installed
  const MainLoopHooks hooks{.finished = [&] { return loop.finished(); },
                            .tick = [&] { return loop.next_sensor_tick(); },
                            .started = [&] { return loop.started(); },
                            .waiting_for =
                                [&] {
                                  return loop.waiting_for_command() ? "an acceleration command"
                                                                    : "a sensor sample";
                                },
                            // Realtime: no fresh command within the wait: act on the newest one.
                            .timed =
                                [&](std::int64_t now) {
                                  service.write(loop.on_deadline(now));
                                  return loop.deadline_ns();
                                },
                            .period_ns = lockstep ? 0 : ctx.period_ns};
  const int exit_code = run_main_loop(ctx, watch, sync, lk, events, loop.rejected(), hooks);
  sync.stop(lk);
  on_sensor.reset();
  on_command.reset();

  if (exit_code != launch::kExitOk) {
    // Leaving abnormally (signal, stall): tell the drive to hold zero
    // current now instead of waiting for its own watchdog.
    EventLog ignored;
    write_stamped(ctx, io.actuation_out, loop.abort_actuation(), StreamId::actuation, ignored);
    (void)io.actuation_out.wait_for_acks(std::chrono::milliseconds(200));
    ctx.log->warn("sent SAFE (zero current) to the drive");
  }
  if (lockstep) (void)io.actuation_out.wait_for_acks(std::chrono::seconds(2));
  const NodeLoop::Stats& st = loop.stats();
  ctx.log->info("{} ticks, {} without a fresh command, {} samples rejected", loop.ticks_done(),
                st.no_fresh_command, loop.rejected().total());
  const auto mean_us = [](std::int64_t sum, std::uint64_t count) {
    return count ? 1e-3 * static_cast<double>(sum) / static_cast<double>(count) : 0.0;
  };
  end_run(ctx, peers, to_string(role), exit_code, loop.ticks_done(), loop.rejected(),
          {{"no_fresh_command_ticks", st.no_fresh_command},
           {"sensor_age_mean_us", mean_us(st.sensor_age_sum_ns, st.sensor_age_count)},
           {"command_age_mean_us", mean_us(st.command_age_sum_ns, st.command_age_count)},
           {"manipulator", s.manipulators[manipulator].id}});
  return exit_code;
}

}  // namespace teleop::process
