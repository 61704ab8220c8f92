#include "teleop/transport/shutdown.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>

#include "dds_util.hpp"
#include "teleop/launch/stop_signals.hpp"

namespace teleop::transport {

struct ShutdownSignal::Impl {
  launch::StopSignals signals;
  GuardCondition guard;
  std::atomic<bool> stopping{false};
  std::thread watcher;

  Impl(GuardCondition g, std::initializer_list<int> sigs) : signals(sigs), guard(std::move(g)) {}

  void run() {
    char buf[64];
    for (;;) {
      const ssize_t n = ::read(signals.wake_fd(), buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || stopping.load()) return;
      (void)guard.trigger();  // normal thread context: allowed here
    }
  }
};

ShutdownSignal::ShutdownSignal(GuardCondition guard, std::initializer_list<int> signals) {
  try {
    impl_ = std::make_unique<Impl>(std::move(guard), signals);
  } catch (const std::logic_error& e) {
    detail::fail("ShutdownSignal", "construct", DDS_RETCODE_PRECONDITION_NOT_MET, e.what());
  } catch (const std::system_error& e) {
    detail::fail("ShutdownSignal", "construct", DDS_RETCODE_ERROR, e.what());
  }
  impl_->watcher = std::thread([impl = impl_.get()] { impl->run(); });
}

ShutdownSignal::~ShutdownSignal() {
  impl_->stopping.store(true);
  impl_->signals.wake();
  impl_->watcher.join();
}

bool ShutdownSignal::requested() noexcept { return launch::stop_requested(); }
void ShutdownSignal::request() noexcept { launch::request_stop(); }

}  // namespace teleop::transport
