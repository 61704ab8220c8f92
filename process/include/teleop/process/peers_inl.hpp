#pragma once

#include <chrono>

namespace teleop::process {

template <typename Ready, typename Missing>
StartupResult wait_for(Context& ctx, Peers& peers, double timeout_s, Ready ready, Missing missing,
                       PeerState state) {
  transport::WaitSet ws;
  ws.attach(peers.read_condition());
  const std::int64_t deadline = monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  std::int64_t next_beat = 0;
  StartupResult result;
  for (;;) {
    const std::string mismatch = peers.poll();
    if (!mismatch.empty()) {
      result = {2, mismatch};
      break;
    }
    if (ready()) return result;
    if (transport::ShutdownSignal::requested()) {
      result = {130, "interrupted while waiting for peers"};
      break;
    }
    const std::int64_t now = monotonic_ns();
    if (now >= deadline) {
      result = {1, "timed out after " + std::to_string(timeout_s) + " s waiting for " + missing()};
      break;
    }
    if (now >= next_beat) {
      peers.announce(state);
      next_beat = now + 100'000'000;
    }
    (void)ws.wait(std::chrono::milliseconds(20));
  }
  ctx.log->error("{}", result.message);
  peers.announce(PeerState::failed);
  return result;
}

}  // namespace teleop::process
