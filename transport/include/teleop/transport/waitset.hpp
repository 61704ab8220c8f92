#pragma once
// Waiting: read conditions, guard conditions, waitsets.
//
// A loop blocks in WaitSet::wait() on the read conditions of its inputs plus
// a GuardCondition that shutdown triggers (see shutdown.hpp for the
// signal-safe path). Note: an EMPTY waitset returns immediately, and Cyclone
// measures waitset timeouts on the wall clock; realtime loops pass a relative
// timeout computed from their CLOCK_MONOTONIC deadline.

#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "teleop/transport/entity.hpp"
#include "teleop/transport/error.hpp"

namespace teleop::transport {

/// Triggered while its reader holds any sample (valid or not). Obtain from
/// Reader<T>::read_condition(). Keeps the reader alive.
class ReadCondition : public detail::Wrapper {
 public:
  /// reader_node: the reader's detail::Node (see Reader<T>::node()).
  explicit ReadCondition(const detail::NodePtr& reader_node);
  /// True while the reader holds samples.
  [[nodiscard]] bool triggered() const noexcept;
};

/// A manually triggered condition (shutdown, "stop waiting" from another
/// thread). trigger() is thread-safe but NOT async-signal-safe: never call
/// it from a signal handler; use ShutdownSignal. Stays triggered until
/// reset(). Not tied to a participant: attachable to any WaitSet.
class GuardCondition : public detail::Wrapper {
 public:
  GuardCondition();
  Status trigger() const noexcept;
  Status reset() const noexcept;
  [[nodiscard]] bool triggered() const noexcept;
};

/// Owned by the library root, not a participant, so it can wait on the
/// conditions of every participant/domain in the process.
class WaitSet {
 public:
  WaitSet();

  /// Attach a condition; `token` is reported by wait(timeout, out) when it
  /// triggers. The waitset keeps attached conditions alive. Setup only:
  /// throws TransportError.
  void attach(const ReadCondition& condition, std::intptr_t token = 0);
  void attach(const GuardCondition& condition, std::intptr_t token = 0);
  void detach(const ReadCondition& condition);
  void detach(const GuardCondition& condition);

  /// Blocks until a condition triggers or `timeout` passes. Returns the
  /// number of triggered conditions, 0 on timeout, or a negative DDS return
  /// code. Does not allocate.
  [[nodiscard]] std::int32_t wait(std::chrono::nanoseconds timeout) const noexcept;
  /// As wait(timeout), and writes the tokens of (up to out.size()) triggered
  /// conditions into `out`.
  [[nodiscard]] std::int32_t wait(std::chrono::nanoseconds timeout,
                                  std::span<std::intptr_t> out) const noexcept;

  [[nodiscard]] EntityHandle handle() const noexcept { return node_->entity.get(); }

 private:
  void attach_node(const detail::NodePtr& condition, std::intptr_t token);
  void detach_node(const detail::NodePtr& condition);
  detail::NodePtr node_;
  std::vector<detail::NodePtr> attached_;
};

}  // namespace teleop::transport
