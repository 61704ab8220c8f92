#pragma once
// Error reporting of the transport layer.
//
// Contract: setup calls (creating participants, topics, readers, writers,
// waitsets, QoS) throw TransportError on any failure; hot-path calls (write,
// take, wait, trigger) are noexcept and return a Status / count instead, so a
// control loop never unwinds through Cyclone's C code.

#include <cstdint>
#include <stdexcept>
#include <string>

namespace teleop::transport {

/// dds_strretcode(): Cyclone's short text for a DDS return code ("Timeout").
[[nodiscard]] const char* retcode_text(std::int32_t rc) noexcept;

/// A failed DDS setup call. what() reads
///   "<entity>: <call> failed: <retcode text> (<rc>)[: <detail>]"
/// where detail carries whatever Cyclone logged (e.g. the config parser's
/// error) while the call ran.
class TransportError : public std::runtime_error {
 public:
  TransportError(std::string entity, std::string call, std::int32_t rc, std::string detail = {});

  [[nodiscard]] const std::string& entity() const noexcept { return entity_; }
  [[nodiscard]] const std::string& call() const noexcept { return call_; }
  [[nodiscard]] std::int32_t code() const noexcept { return rc_; }
  [[nodiscard]] const std::string& detail() const noexcept { return detail_; }

 private:
  std::string entity_;
  std::string call_;
  std::int32_t rc_;
  std::string detail_;
};

/// Result of a hot-path call: a DDS return code (0 == DDS_RETCODE_OK).
class [[nodiscard]] Status {
 public:
  constexpr Status() noexcept = default;
  constexpr explicit Status(std::int32_t rc) noexcept : rc_(rc) {}

  [[nodiscard]] constexpr bool ok() const noexcept { return rc_ == 0; }
  constexpr explicit operator bool() const noexcept { return ok(); }
  [[nodiscard]] constexpr std::int32_t code() const noexcept { return rc_; }
  /// DDS_RETCODE_TIMEOUT: a reliable writer blocked past its max blocking time.
  [[nodiscard]] bool timed_out() const noexcept;
  [[nodiscard]] const char* text() const noexcept { return retcode_text(rc_); }

 private:
  std::int32_t rc_ = 0;
};

}  // namespace teleop::transport
