#pragma once
// Private helpers of teleop_transport (not installed, not included by users).
#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "teleop/transport/entity.hpp"
#include "teleop/transport/error.hpp"

namespace teleop::transport::detail {

/// Throws TransportError(entity, call, rc, detail).
[[noreturn]] void fail(std::string_view entity, std::string_view call, dds_return_t rc,
                       std::string detail = {});

/// Returns rc when it is not an error (>= 0), otherwise throws.
inline dds_return_t check(dds_return_t rc, std::string_view entity, std::string_view call) {
  if (rc < 0) fail(entity, call, rc);
  return rc;
}

/// A duration as a DDS duration: nanoseconds::max() -> DDS_INFINITY;
/// negative -> DDS_INFINITY (used for "until further notice" durations).
inline dds_duration_t to_dds_duration(std::chrono::nanoseconds d) noexcept {
  if (d == std::chrono::nanoseconds::max() || d.count() < 0) return DDS_INFINITY;
  return static_cast<dds_duration_t>(d.count());
}

/// A timeout for blocking calls: negative -> 0 (poll), max() -> DDS_INFINITY.
inline dds_duration_t to_dds_timeout(std::chrono::nanoseconds d) noexcept {
  if (d == std::chrono::nanoseconds::max()) return DDS_INFINITY;
  return d.count() < 0 ? 0 : static_cast<dds_duration_t>(d.count());
}

inline NodePtr make_node(dds_entity_t handle, NodePtr parent, NodePtr aux, std::string name) {
  return std::make_shared<const Node>(Entity{handle}, std::move(parent), std::move(aux),
                                      std::move(name));
}

/// While alive, collects the warnings/errors Cyclone logs on THIS thread
/// (e.g. config parse errors during dds_create_domain), still forwarding
/// them to the installed handler or stderr.
class LogCapture {
 public:
  LogCapture();
  ~LogCapture();
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  /// "msg1; msg2" of what was captured so far.
  [[nodiscard]] std::string text() const { return captured_; }

 private:
  std::string captured_;
  std::string* previous_;
};

}  // namespace teleop::transport::detail
