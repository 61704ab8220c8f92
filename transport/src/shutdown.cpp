#include "teleop/transport/shutdown.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <thread>
#include <utility>
#include <vector>

#include "dds_util.hpp"

namespace teleop::transport {
namespace {

// Touched from signal handlers: lock-free atomics only.
std::atomic<bool> g_requested{false};
std::atomic<int> g_pipe_write{-1};
std::atomic<bool> g_instance_exists{false};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "signal-handler state must be lock-free");

// Async-signal-safe: an atomic store and write(2); errno preserved.
void notify() noexcept {
  g_requested.store(true);
  const int fd = g_pipe_write.load();
  if (fd >= 0) {
    const int saved = errno;
    const char byte = 1;
    (void)!::write(fd, &byte, 1);  // non-blocking: a full pipe already holds a wake-up
    errno = saved;
  }
}

extern "C" void teleop_transport_on_signal(int) { notify(); }

}  // namespace

struct ShutdownSignal::Impl {
  GuardCondition guard;
  int read_fd = -1;
  int write_fd = -1;
  std::atomic<bool> stopping{false};
  std::thread watcher;
  std::vector<std::pair<int, struct sigaction>> previous;

  explicit Impl(GuardCondition g) : guard(std::move(g)) {}

  void run() {
    char buf[64];
    for (;;) {
      const ssize_t n = ::read(read_fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || stopping.load()) return;
      (void)guard.trigger();  // normal thread context: allowed here
    }
  }

  void teardown() noexcept {
    for (auto& [sig, old] : previous) (void)::sigaction(sig, &old, nullptr);
    previous.clear();
    g_pipe_write.store(-1);
    if (watcher.joinable()) {
      stopping.store(true);
      const char byte = 0;
      (void)!::write(write_fd, &byte, 1);
      watcher.join();
    }
    if (read_fd >= 0) ::close(read_fd);
    if (write_fd >= 0) ::close(write_fd);
    read_fd = write_fd = -1;
  }
};

ShutdownSignal::ShutdownSignal(GuardCondition guard, std::initializer_list<int> signals) {
  if (g_instance_exists.exchange(true)) {
    detail::fail("ShutdownSignal", "construct", DDS_RETCODE_PRECONDITION_NOT_MET,
                 "only one ShutdownSignal may exist at a time");
  }
  impl_ = std::make_unique<Impl>(std::move(guard));
  try {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) detail::fail("ShutdownSignal", "pipe2", DDS_RETCODE_ERROR);
    impl_->read_fd = fds[0];
    impl_->write_fd = fds[1];
    if (::fcntl(impl_->write_fd, F_SETFL, O_NONBLOCK) != 0) detail::fail("ShutdownSignal", "fcntl", DDS_RETCODE_ERROR);
    g_requested.store(false);
    impl_->watcher = std::thread([impl = impl_.get()] { impl->run(); });
    g_pipe_write.store(impl_->write_fd);
    for (const int sig : signals) {
      struct sigaction sa {};
      sa.sa_handler = teleop_transport_on_signal;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = SA_RESTART;
      struct sigaction old {};
      if (::sigaction(sig, &sa, &old) != 0) {
        detail::fail("ShutdownSignal", "sigaction(" + std::to_string(sig) + ")", DDS_RETCODE_BAD_PARAMETER);
      }
      impl_->previous.emplace_back(sig, old);
    }
  } catch (...) {
    impl_->teardown();
    g_instance_exists.store(false);
    throw;
  }
}

ShutdownSignal::~ShutdownSignal() {
  impl_->teardown();
  g_instance_exists.store(false);
}

bool ShutdownSignal::requested() noexcept { return g_requested.load(); }
void ShutdownSignal::request() noexcept { notify(); }

}  // namespace teleop::transport
