#pragma once
// Routing Cyclone's own log output (warnings, errors, config problems).

#include <cstdint>
#include <functional>
#include <string_view>

namespace teleop::transport {

enum class DdsLogLevel : std::uint8_t { fatal, error, warning, info };

/// Called from any thread, including Cyclone's receive threads: keep it
/// short and do not throw (an exception is swallowed). The message has no
/// trailing newline.
using DdsLogHandler =
    std::function<void(DdsLogLevel level, std::uint32_t domain_id, std::string_view message)>;

/// Installs (or, with an empty handler, removes, restoring Cyclone's own
/// stderr sink) a process-wide handler for Cyclone's log messages, e.g. to
/// forward them into the process log. Thread-safe.
void set_dds_log_handler(DdsLogHandler handler);

}  // namespace teleop::transport
