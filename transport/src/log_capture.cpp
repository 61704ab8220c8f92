// Cyclone's log sink is process-global. We install our own sink while either
// a user handler is set or some thread is capturing (LogCapture), and give
// the default sink back otherwise. Lock order: g_install_mu is never taken by
// the sink (dds_set_log_sink synchronises with logging threads, so holding a
// lock the sink also takes while calling it could deadlock); the sink only
// takes g_handler_mu, which is never held across a Cyclone call.
#include <cstdio>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <string_view>

#include "dds_util.hpp"
#include "teleop/transport/log.hpp"

namespace teleop::transport {
namespace {

std::mutex g_install_mu;
int g_capturers = 0;            // guarded by g_install_mu
bool g_have_handler = false;    // guarded by g_install_mu
bool g_sink_installed = false;  // guarded by g_install_mu

std::shared_mutex g_handler_mu;
DdsLogHandler g_handler;  // guarded by g_handler_mu

thread_local std::string* t_capture = nullptr;

DdsLogLevel level_of(uint32_t priority) noexcept {
  if (priority & DDS_LC_FATAL) return DdsLogLevel::fatal;
  if (priority & DDS_LC_ERROR) return DdsLogLevel::error;
  if (priority & DDS_LC_WARNING) return DdsLogLevel::warning;
  return DdsLogLevel::info;
}

extern "C" void teleop_transport_log_sink(void*, const dds_log_data_t* data) {
  // data->message is the bare message; Cyclone's default header
  // ("<time> [<domain>] <thread>: ") sits in the hdrsize bytes just before
  // it in the same buffer. Keep the header for stderr, drop it otherwise.
  const std::string_view full(data->message - data->hdrsize, data->hdrsize + data->size);
  std::string_view msg(data->message, data->size);
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.remove_suffix(1);
  const DdsLogLevel level = level_of(data->priority);
  try {
    if (t_capture != nullptr && level != DdsLogLevel::info) {
      if (!t_capture->empty()) t_capture->append("; ");
      t_capture->append(msg);
    }
    std::shared_lock lock(g_handler_mu);
    if (g_handler) {
      g_handler(level, data->domid, msg);
      return;
    }
  } catch (...) {
    // Never let an exception cross into Cyclone's C code.
  }
  // No handler: print like Cyclone's default sink would (one line each).
  std::fwrite(full.data(), 1, full.size(), stderr);
  if (full.empty() || full.back() != '\n') std::fputc('\n', stderr);
}

// Call with g_install_mu held.
void update_sink_locked() {
  const bool want = g_have_handler || g_capturers > 0;
  if (want == g_sink_installed) return;
  dds_set_log_sink(want ? teleop_transport_log_sink : nullptr, nullptr);
  g_sink_installed = want;
}

}  // namespace

void set_dds_log_handler(DdsLogHandler handler) {
  std::lock_guard install(g_install_mu);
  const bool have = static_cast<bool>(handler);
  {
    std::unique_lock lock(g_handler_mu);
    g_handler = std::move(handler);
  }
  g_have_handler = have;
  update_sink_locked();
}

namespace detail {

LogCapture::LogCapture() : previous_(t_capture) {
  t_capture = &captured_;
  std::lock_guard install(g_install_mu);
  ++g_capturers;
  update_sink_locked();
}

LogCapture::~LogCapture() {
  t_capture = previous_;
  std::lock_guard install(g_install_mu);
  --g_capturers;
  update_sink_locked();
}

}  // namespace detail
}  // namespace teleop::transport
