#include "teleop/process/link_process.hpp"

#include <sys/prctl.h>

#include <algorithm>
#include <chrono>

#include "teleop/launch/cli.hpp"
#include "teleop/transport/shutdown.hpp"

namespace teleop::process {

namespace {

// Readers of the bridge never see what their own participant wrote: the
// bridge reads and writes the same topics in each domain.
transport::Qos ignoring_local(const transport::Qos& q) {
  transport::Qos c = q;
  c.ignore_local();
  return c;
}

// A CLOCK_MONOTONIC instant as a steady_clock time point: libstdc++'s
// steady_clock is CLOCK_MONOTONIC, and condition_variable::wait_until with
// it waits for that absolute instant (pthread_cond_clockwait).
std::chrono::steady_clock::time_point monotonic_point(std::int64_t ns) {
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(ns));
}

// The forwarding thread wakes at least this often with nothing to release
// (a receipt due sooner wakes it at once).
constexpr std::int64_t kIdleWakeNs = 100'000'000;
// Lockstep rejections logged one by one (the rest are counted).
constexpr std::uint64_t kRejectionsLogged = 10;

}  // namespace

// One site's endpoints. A (the coordinator's): states out, commands in (the
// remote manipulators' partitions), truths out. B: states in, commands out
// (each into its manipulator's partition), truths in. Heartbeats both.
struct LinkProcess::Site {
  Site(Context& ctx, bool coordinator_site, const std::vector<std::size_t>& remote)
      : topics(ctx),
        // As Peers: the heartbeat topic's QoS is one for the whole system.
        hb_topic(ctx.participant, transport::qos::heartbeat(std::chrono::seconds(2))),
        hb_in(ctx.subscriber, hb_topic, ignoring_local(hb_topic.qos())),
        hb_out(ctx.publisher, hb_topic) {
    if (coordinator_site) {
      state_out.emplace(ctx.publisher, topics.state);
      accel_sub.emplace(ctx.subscriber_for(remote));
      accel_in.emplace(*accel_sub, topics.accel, ignoring_local(topics.accel.qos()));
      truth_out.emplace(ctx.publisher, topics.plant_truth);
      return;
    }
    state_in.emplace(ctx.subscriber, topics.state, ignoring_local(topics.state.qos()));
    truth_in.emplace(ctx.subscriber, topics.plant_truth, ignoring_local(topics.plant_truth.qos()));
    // The bridge is the far site's only coordinator: it writes as the
    // primary would (the hot standby's failover happens at site A, where
    // the bridge's reader takes the strongest coordinator's commands).
    transport::Qos accel_qos = topics.accel.qos();
    if (ctx.options.mode == Mode::realtime) accel_qos.exclusive_ownership(kPrimaryStrength);
    accel_out.resize(ctx.scenario.manipulators.size());
    accel_pub.reserve(remote.size());
    for (std::size_t i : remote) {
      accel_pub.push_back(ctx.publisher_for({i}));
      accel_out[i].emplace(accel_pub.back(), topics.accel, accel_qos);
    }
  }

  Topics topics;
  transport::Topic<msg::Heartbeat> hb_topic;
  transport::Reader<msg::Heartbeat> hb_in;
  transport::Writer<msg::Heartbeat> hb_out;
  std::optional<transport::Writer<msg::ManipulatorState>> state_out;
  std::optional<transport::Reader<msg::ManipulatorState>> state_in;
  std::optional<transport::Subscriber> accel_sub;
  std::optional<transport::Reader<msg::AccelerationCommand>> accel_in;
  std::vector<transport::Publisher> accel_pub;
  std::vector<std::optional<transport::Writer<msg::AccelerationCommand>>> accel_out;
  std::optional<transport::Writer<msg::PlantTruth>> truth_out;
  std::optional<transport::Reader<msg::PlantTruth>> truth_in;
};

LinkProcess::LinkProcess(Context& a, Context& b, LinkBridge& bridge)
    : a_(a), b_(b), bridge_(bridge) {
  for (std::size_t i = 0; i < a.scenario.manipulators.size(); ++i) {
    if (bridge.remote(i)) remote_.push_back(i);
  }
  if (remote_.empty()) {
    throw std::invalid_argument("link: no manipulator is on the far site: nothing would cross");
  }
  site_a_ = std::make_unique<Site>(a, true, remote_);
  site_b_ = std::make_unique<Site>(b, false, remote_);
}

LinkProcess::~LinkProcess() { stop_realtime(); }

void LinkProcess::note_rejected(const char* what, std::size_t i, std::uint64_t tick,
                                std::uint64_t expected) {
  if (++rejected_logged_ > kRejectionsLogged) return;
  a_.log->error(
      "lockstep: rejected the {} of manipulator {} for tick {}: the next is tick {} (a sample "
      "out of order breaks the deliveries' determinism){}",
      what, i, tick, expected,
      rejected_logged_ == kRejectionsLogged ? "; further rejections are only counted" : "");
}

// Hands each sample of `in` to the bridge (cross: the bridge's method) and
// writes what comes back at once (lockstep) or wakes the forwarding thread
// when the new sample is due before its planned wake (realtime).
template <typename T, typename Cross, typename Write>
void LinkProcess::receive(const transport::Reader<T>& in, const char* what, control::LinkWay way,
                          Cross cross, Write write) {
  (void)in.take_all([&](const T& s, const transport::SampleInfo& info) {
    if (!info.valid_data) return;
    const std::int64_t now = monotonic_ns();
    last_activity_ns_.store(now, std::memory_order_relaxed);
    T out{};
    Crossing c;
    bool wake = false;
    std::uint64_t expected = 0;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      c = cross(s, now, out);
      if (c == Crossing::queued) wake = bridge_.next_release_ns() < wake_at_;
      if (c == Crossing::rejected) expected = bridge_.expected_tick(way, s.manipulator);
    }
    if (wake) cv_.notify_one();
    if (c == Crossing::forward) {
      if (!write(out)) write_failures_.fetch_add(1, std::memory_order_relaxed);
    } else if (c == Crossing::rejected && bridge_.mode() == Mode::lockstep) {
      note_rejected(what, s.manipulator, s.tick, expected);
    }
  });
}

void LinkProcess::on_states() {
  receive(
      *site_b_->state_in, "state", control::to_coordinator,
      [this](const msg::ManipulatorState& s, std::int64_t now, msg::ManipulatorState& out) {
        return bridge_.state(s, now, out);
      },
      [this](const msg::ManipulatorState& out) {
        return static_cast<bool>(site_a_->state_out->write(out, a_.tick_stamp_ns(out.tick)));
      });
}

void LinkProcess::on_commands() {
  receive(
      *site_a_->accel_in, "command", control::from_coordinator,
      [this](const msg::AccelerationCommand& s, std::int64_t now, msg::AccelerationCommand& out) {
        return bridge_.command(s, now, out);
      },
      [this](const msg::AccelerationCommand& out) {
        return static_cast<bool>(
            site_b_->accel_out[out.manipulator]->write(out, b_.tick_stamp_ns(out.tick)));
      });
}

void LinkProcess::on_heartbeats(control::LinkWay way) {
  Site& from = way == control::to_coordinator ? *site_b_ : *site_a_;
  Site& to = way == control::to_coordinator ? *site_a_ : *site_b_;
  (void)from.hb_in.take_all([&](const msg::Heartbeat& hb, const transport::SampleInfo& info) {
    if (!info.valid_data && info.instance_state == transport::InstanceState::alive) return;
    const std::int64_t now = monotonic_ns();
    bool wake = false;
    bool pass_now = false;
    Crossing c = Crossing::queued;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      if (info.valid_data) {
        c = bridge_.heartbeat(way, hb, now);
      } else {
        // The peer's writer is gone at its site: so it shall be at the other.
        pass_now = bridge_.heartbeat_gone(way, hb.role, hb.instance);
      }
      wake = bridge_.mode() == Mode::realtime && bridge_.next_release_ns() < wake_at_;
    }
    if (wake) cv_.notify_one();
    transport::Status st{0};
    if (pass_now) st = to.hb_out.unregister_instance(hb);
    if (c == Crossing::forward) st = to.hb_out.write(hb);
    if (!st) write_failures_.fetch_add(1, std::memory_order_relaxed);
  });
}

// The recording channel, at once and unchanged (its source time too), in
// one message per take as the plant sent them (write batching: a write
// each would be a reliable message per sample, the bridge's largest cost).
void LinkProcess::take_truths() {
  bool any = false;
  (void)site_b_->truth_in->take_all([&](const msg::PlantTruth& s,
                                        const transport::SampleInfo& info) {
    if (!info.valid_data) return;
    Crossing c;
    {
      const std::lock_guard<std::mutex> lock(mu_);
      c = bridge_.truth(s);
    }
    if (c != Crossing::forward) return;
    any = true;
    if (!site_a_->truth_out->write_deferred(s,
                                            std::max<std::int64_t>(0, info.source_timestamp_ns))) {
      write_failures_.fetch_add(1, std::memory_order_relaxed);
    }
  });
  if (!any) return;
  site_a_->truth_out->flush();
  last_activity_ns_.store(monotonic_ns(), std::memory_order_relaxed);
}

void LinkProcess::lockstep_take() {
  on_states();
  on_commands();
  on_heartbeats(control::to_coordinator);
  on_heartbeats(control::from_coordinator);
}

void LinkProcess::write_released(const Released& r) {
  transport::Status st{0};
  Site& to = r.way == control::to_coordinator ? *site_a_ : *site_b_;
  switch (r.kind) {
    case Released::Kind::state: st = site_a_->state_out->write(r.state); break;
    case Released::Kind::command:
      st = site_b_->accel_out[r.command.manipulator]->write(r.command);
      break;
    case Released::Kind::heartbeat: st = to.hb_out.write(r.heartbeat); break;
    case Released::Kind::heartbeat_gone: st = to.hb_out.unregister_instance(r.heartbeat); break;
  }
  if (!st) write_failures_.fetch_add(1, std::memory_order_relaxed);
}

// Realtime: releases each sample when due. The lock is held only to pop
// and to plan the next wake, never across a write.
void LinkProcess::forward_loop() {
  // A normal thread's timed waits end up to 50 µs late (the default timer
  // slack), on top of the wake-up; SCHED_FIFO threads have none anyway.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  std::unique_lock<std::mutex> lk(mu_);
  while (!stopping_) {
    const std::int64_t now = monotonic_ns();
    if (bridge_.pop_due(now, released_)) {
      lk.unlock();
      write_released(released_);
      if (released_.kind == Released::Kind::state || released_.kind == Released::Kind::command) {
        last_activity_ns_.store(monotonic_ns(), std::memory_order_relaxed);
      }
      lk.lock();
      continue;
    }
    wake_at_ = std::min(bridge_.next_release_ns(), now + kIdleWakeNs);
    cv_.wait_until(lk, monotonic_point(wake_at_));
  }
}

void LinkProcess::start_realtime() {
  forwarder_ = std::thread([this] { forward_loop(); });
  listeners_.push_back(std::make_unique<transport::DataListener>(site_b_->state_in->node(),
                                                                 [this] { on_states(); }));
  listeners_.push_back(std::make_unique<transport::DataListener>(site_a_->accel_in->node(),
                                                                 [this] { on_commands(); }));
  listeners_.push_back(std::make_unique<transport::DataListener>(
      site_b_->hb_in.node(), [this] { on_heartbeats(control::to_coordinator); }));
  listeners_.push_back(std::make_unique<transport::DataListener>(
      site_a_->hb_in.node(), [this] { on_heartbeats(control::from_coordinator); }));
  // What came before the listeners were attached triggers none of them.
  lockstep_take();
}

void LinkProcess::stop_realtime() {
  listeners_.clear();  // waits for a running callback (which never holds mu_ long)
  if (!forwarder_.joinable()) return;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  forwarder_.join();
}

int LinkProcess::verdict(std::int64_t started_ns, const std::atomic<bool>* stop) {
  if (transport::ShutdownSignal::requested() || (stop && stop->load())) {
    return launch::kExitInterrupted;
  }
  bool heard_a = false, heard_b = false, finished = false, idle = false;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    heard_a = bridge_.heard(control::from_coordinator);
    heard_b = bridge_.heard(control::to_coordinator);
    finished = bridge_.peers_finished();
    idle = !bridge_.samples_in_flight();
  }
  const std::int64_t now = monotonic_ns();
  const auto timeout_ns = static_cast<std::int64_t>(a_.options.startup_timeout_s * 1e9);
  if (!(heard_a && heard_b) && now - started_ns > timeout_ns) {
    a_.log->error(
        "no heartbeat within {} s from {}: are the processes started with --system-id {} and "
        "--mode {}, site A's on domain {} and site B's on domain {}?",
        a_.options.startup_timeout_s,
        !heard_a && !heard_b ? "either site" : (!heard_a ? "site A" : "site B"),
        a_.options.system_id, to_string(a_.options.mode), a_.options.domain, b_.options.domain);
    return launch::kExitFailure;
  }
  const std::int64_t quiet = now - last_activity_ns_.load(std::memory_order_relaxed);
  if (finished && idle && quiet >= kQuietEndNs) {
    a_.log->info("every peer has ended and nothing crossed for {} s: done", kQuietEndNs * 1e-9);
    return launch::kExitOk;
  }
  return -1;
}

int LinkProcess::run(const transport::GuardCondition& wake, const std::atomic<bool>* stop) {
  transport::WaitSet ws;
  ws.attach(wake);
  ws.attach(site_b_->truth_in->read_condition());
  const bool lockstep = bridge_.mode() == Mode::lockstep;
  if (lockstep) {
    ws.attach(site_b_->state_in->read_condition());
    ws.attach(site_a_->accel_in->read_condition());
    ws.attach(site_a_->hb_in.read_condition());
    ws.attach(site_b_->hb_in.read_condition());
  } else {
    start_realtime();
  }
  const std::int64_t started = monotonic_ns();
  last_activity_ns_.store(started);
  int rc = -1;
  while (rc < 0) {
    (void)ws.wait(std::chrono::milliseconds(100));
    if (lockstep) lockstep_take();
    take_truths();
    rc = verdict(started, stop);
  }
  stop_realtime();
  return rc;
}

nlohmann::json LinkProcess::report() const {
  const control::LinkConfig& c = bridge_.config();
  auto direction = [](const control::LinkDirection& d) {
    return nlohmann::json{{"delay_s", d.delay_s}, {"jitter_s", d.jitter_s}, {"loss", d.loss}};
  };
  nlohmann::json remote = nlohmann::json::array();
  for (std::size_t i : remote_) remote.push_back(a_.scenario.manipulators[i].id);
  const std::lock_guard<std::mutex> lock(mu_);
  return {{"mode", to_string(bridge_.mode())},
          {"domain_a", a_.options.domain},
          {"domain_b", b_.options.domain},
          {"system_id", a_.options.system_id},
          {"remote_manipulators", remote},
          {"link",
           {{"period_s", c.period_s},
            {"seed", c.seed},
            {"states", direction(c.direction[control::to_coordinator])},
            {"commands", direction(c.direction[control::from_coordinator])},
            {"spikes", c.spikes.size()},
            {"max_delay_ticks", control::max_delay_ticks(c)}}},
          {"totals", bridge_.totals()},
          {"streams", bridge_.figures()},
          {"write_failures", write_failures_.load()}};
}

}  // namespace teleop::process
