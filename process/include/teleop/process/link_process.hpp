// teleop_link's DDS side: one participant per site (a Context each, A the
// coordinator's domain, B the far site's), the readers and writers of what
// crosses, and the run: the samples go through a LinkBridge
// (link_bridge.hpp), which decides what each becomes.
//
// Lockstep: one thread waits on every reader and forwards at once what the
// bridge gives back (deliveries by ticks). Realtime: data-available
// listeners stamp each sample on arrival and hand it to the bridge under a
// short lock; a forwarding thread sleeps until the next planned release
// (an absolute CLOCK_MONOTONIC deadline) and writes it. The recording
// channel (PlantTruth, B → A) is forwarded at once by the waiting thread in
// both modes, with its reliable keep-all recording QoS.
//
// Every reader ignores its own participant's writers, so nothing the bridge
// wrote is read back and forwarded again. The bridge announces no heartbeat
// of its own: it is the link, not a process of the system.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/process/common.hpp"
#include "teleop/process/link_bridge.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/transport/listener.hpp"

namespace teleop::process {

class LinkProcess {
 public:
  // `a`: site A (the coordinator's domain), `b`: site B; the same scenario
  // and mode. Creates every reader and writer (throws on a DDS error).
  LinkProcess(Context& a, Context& b, LinkBridge& bridge);
  ~LinkProcess();
  LinkProcess(const LinkProcess&) = delete;
  LinkProcess& operator=(const LinkProcess&) = delete;

  // Runs until SIGINT/SIGTERM or `stop` (130), every peer seen has ended
  // and 1 s passed without a state, command or truth to forward (0), or no heartbeat came from
  // one of the sites within the startup timeout (1). `wake` (attached to
  // the waits) is what the shutdown triggers.
  int run(const transport::GuardCondition& wake, const std::atomic<bool>* stop = nullptr);

  // The counters and figures of the run, for the report and the log.
  nlohmann::json report() const;

  // The time the run ends on once every peer has ended and nothing moved.
  static constexpr std::int64_t kQuietEndNs = 1'000'000'000;

 private:
  struct Site;
  template <typename T, typename Cross, typename Write>
  void receive(const transport::Reader<T>& in, const char* what, control::LinkWay way, Cross cross,
               Write write);
  void lockstep_take();
  void take_truths();
  void on_states();
  void on_commands();
  void on_heartbeats(control::LinkWay way);
  void write_released(const Released& r);
  void forward_loop();
  void start_realtime();
  void stop_realtime();
  int verdict(std::int64_t started_ns, const std::atomic<bool>* stop);
  void note_rejected(const char* what, std::size_t i, std::uint64_t tick, std::uint64_t expected);

  Context& a_;
  Context& b_;
  LinkBridge& bridge_;
  std::unique_ptr<Site> site_a_;
  std::unique_ptr<Site> site_b_;
  std::vector<std::size_t> remote_;  // the far site's manipulators

  // Realtime: the bridge, the forwarding thread's planned wake and its stop
  // flag, under mu_; the listeners lock it for a receipt only.
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::int64_t wake_at_ = 0;
  bool stopping_ = false;
  Released released_;  // the forwarding thread's alone
  std::thread forwarder_;
  std::vector<std::unique_ptr<transport::DataListener>> listeners_;

  // When a state, command or truth last came or went: the heartbeats of
  // peers that are done but still beating keep no run alive.
  std::atomic<std::int64_t> last_activity_ns_{0};
  std::atomic<std::uint64_t> write_failures_{0};
  std::uint64_t rejected_logged_ = 0;
};

}  // namespace teleop::process
