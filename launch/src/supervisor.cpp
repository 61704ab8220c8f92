#include "teleop/launch/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "teleop/launch/spawn.hpp"

namespace teleop::launch {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string errno_text(int err) { return std::generic_category().message(err); }

// VmHWM of a live process in KiB; 0 if unreadable (gone, zombie, no access).
long read_vmhwm_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      try {
        return std::stol(line.substr(6));
      } catch (const std::exception&) {
        return 0;
      }
    }
  }
  return 0;
}

// Signals the child's process group while the child still leads it (the
// normal case), else just the child. `pid` must be unreaped, so neither the pid
// nor the group id can have been reused.
void send_signal(pid_t pid, int sig) noexcept {
  if (::getpgid(pid) == pid) {
    ::kill(-pid, sig);
  } else {
    ::kill(pid, sig);
  }
}

int poll_timeout_ms(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::clamp<std::chrono::milliseconds::rep>(left.count(), 0, INT_MAX));
}

Clock::time_point deadline_after(std::chrono::milliseconds timeout) {
  // Clamp so that "wait forever"-like values cannot overflow the time point.
  constexpr std::chrono::milliseconds kMax = std::chrono::hours(24 * 365);
  return Clock::now() + std::clamp(timeout, std::chrono::milliseconds::zero(), kMax);
}

// The child's log, opened for appending (created 0644, parent directories
// created).
UniqueFd open_log(const fs::path& log_file) {
  std::error_code ec;
  if (log_file.has_parent_path()) {
    fs::create_directories(log_file.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create log directory " + log_file.parent_path().string() +
                               ": " + ec.message());
    }
  }
  UniqueFd log(::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
  if (log.get() < 0) {
    throw std::runtime_error("cannot open log file " + log_file.string() + ": " +
                             errno_text(errno));
  }
  return log;
}

std::string local_time_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::localtime_r(&t, &tm);
  char buf[32];
  const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return std::string(buf, n);
}

}  // namespace

Supervisor::Supervisor() = default;

Supervisor::~Supervisor() {
  try {
    terminate_all(std::chrono::milliseconds(2000));
  } catch (...) {
    // Out of memory while building the wait set: fall back to the bluntest
    // correct thing so that no child survives us.
    for (auto& c : children_) {
      if (c.status.state != ChildState::running) continue;
      send_signal(c.status.pid, SIGKILL);
      (void)reap_child(c.status.pid);
    }
  }
  for (auto& c : children_) {
    if (c.pidfd >= 0) ::close(c.pidfd);
  }
}

Supervisor::Child& Supervisor::child(std::size_t index) {
  if (index >= children_.size()) {
    throw std::out_of_range("supervisor: no child with index " + std::to_string(index));
  }
  return children_[index];
}

const Supervisor::Child& Supervisor::child(std::size_t index) const {
  if (index >= children_.size()) {
    throw std::out_of_range("supervisor: no child with index " + std::to_string(index));
  }
  return children_[index];
}

std::size_t Supervisor::add(ChildSpec spec) {
  if (spec.name.empty()) throw std::invalid_argument("supervisor: child without a name");
  if (spec.executable.empty()) {
    throw std::invalid_argument("supervisor: child " + spec.name + " has no executable");
  }
  if (spec.log_file.empty()) {
    throw std::invalid_argument("supervisor: child " + spec.name + " has no log file");
  }
  for (const auto& [key, value] : spec.env) {
    if (key.empty() || key.find('=') != std::string::npos) {
      throw std::invalid_argument("supervisor: child " + spec.name +
                                  ": invalid environment variable name '" + key + "'");
    }
  }
  Child c;
  c.status.name = spec.name;
  c.spec = std::move(spec);
  children_.push_back(std::move(c));
  return children_.size() - 1;
}

void Supervisor::start(std::size_t index) {
  Child& c = child(index);
  if (c.status.state == ChildState::running) {
    throw std::logic_error("supervisor: " + c.spec.name + " is already running");
  }
  spawn(index);
}

void Supervisor::restart(std::size_t index) {
  Child& c = child(index);
  if (c.status.state == ChildState::running) {
    throw std::logic_error("supervisor: cannot restart " + c.spec.name + ": it is still running");
  }
  spawn(index);
}

void Supervisor::start_all() {
  for (std::size_t i = 0; i < children_.size(); ++i) {
    if (children_[i].status.state == ChildState::running) continue;
    if (children_[i].spec.start_delay.count() > 0) {
      std::this_thread::sleep_for(children_[i].spec.start_delay);
    }
    start(i);
  }
}

void Supervisor::spawn(std::size_t index) {
  Child& c = children_[index];
  const ChildSpec& spec = c.spec;
  pid_t pid = 0;
  try {
    // Checked before the log is created (spawn() checks again).
    check_executable(spec.executable);
    const UniqueFd log = open_log(spec.log_file);
    if (c.runs > 0) {
      // Separator so that the runs can be told apart in the shared log.
      const std::string line = "\n===== supervisor: restarting " + spec.name + " at " +
                               local_time_now() + " (start #" + std::to_string(c.runs + 1) +
                               "; previous run: " + describe(index) + ") =====\n";
      [[maybe_unused]] const ssize_t n = ::write(log.get(), line.data(), line.size());
    }
    SpawnSpec s;
    s.executable = spec.executable;
    s.args = spec.args;
    s.env = spec.env;
    s.stdout_fd = log.get();
    s.stderr_fd = log.get();
    s.own_process_group = true;
    s.parent_death_signal = SIGTERM;
    pid = launch::spawn(s);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("cannot start " + spec.name + ": " + e.what());
  }

  // Race-free: the child is ours and unreaped, so `pid` cannot be reused yet.
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  if (pidfd < 0) {
    const int e = errno;
    send_signal(pid, SIGKILL);
    (void)reap_child(pid);
    throw std::runtime_error("cannot start " + spec.name + ": pidfd_open: " + errno_text(e) +
                             " (Linux >= 5.3 required)");
  }

  // An unreported end of the previous run is stale now: the caller restarted it.
  pending_.erase(std::remove(pending_.begin(), pending_.end(), index), pending_.end());
  c.pidfd = pidfd;
  c.runs += 1;
  c.core_dumped = false;
  c.peak_rss_kib = 0;
  c.status.state = ChildState::running;
  c.status.exit_code = 0;
  c.status.signal = 0;
  c.status.pid = pid;
  c.status.ended_at = {};
}

bool Supervisor::reap(std::size_t index, bool block) {
  Child& c = children_[index];
  if (c.status.state != ChildState::running) return false;
  int wstatus = 0;
  pid_t r = 0;
  do {
    r = ::waitpid(c.status.pid, &wstatus, block ? 0 : WNOHANG);
  } while (r < 0 && errno == EINTR);
  if (r == 0) return false;  // still running
  if (r < 0) {
    // ECHILD: someone else reaped it (SIGCHLD ignored, or a waitpid(-1)).
    c.status.state = ChildState::exited;
    c.status.exit_code = -1;
  } else if (WIFEXITED(wstatus)) {
    c.status.state = ChildState::exited;
    c.status.exit_code = WEXITSTATUS(wstatus);
  } else if (WIFSIGNALED(wstatus)) {
    c.status.state = ChildState::signaled;
    c.status.signal = WTERMSIG(wstatus);
    c.core_dumped = WCOREDUMP(wstatus);
  } else {
    return false;  // stop/continue reports are not requested; be defensive
  }
  ::close(c.pidfd);
  c.pidfd = -1;
  c.status.ended_at = Clock::now();
  pending_.push_back(index);
  return true;
}

void Supervisor::reap_ready() {
  for (std::size_t i = 0; i < children_.size(); ++i) reap(i, false);
}

void Supervisor::sample_rss(bool now) {
  const Clock::time_point t = Clock::now();
  if (!now && t - last_rss_sample_ < kRssSampleInterval) return;
  last_rss_sample_ = t;
  for (auto& c : children_) {
    if (c.status.state != ChildState::running) continue;
    c.peak_rss_kib = std::max(c.peak_rss_kib, read_vmhwm_kib(c.status.pid));
  }
}

std::vector<std::size_t> Supervisor::take_pending() {
  std::vector<std::size_t> out;
  out.swap(pending_);
  return out;
}

void Supervisor::wait_until(Clock::time_point deadline, const std::atomic<bool>* stop) {
  std::vector<pollfd> fds;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < children_.size(); ++i) {
    if (children_[i].status.state != ChildState::running) continue;
    fds.push_back(pollfd{children_[i].pidfd, POLLIN, 0});
    idx.push_back(i);
  }
  int timeout_ms = poll_timeout_ms(deadline);
  if (stop != nullptr) {
    timeout_ms = std::min(timeout_ms, static_cast<int>(kStopCheckInterval.count()));
  }
  // With no child running, poll() on zero descriptors is a plain sleep.
  const int r = ::poll(fds.data(), static_cast<nfds_t>(fds.size()), timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return;  // a signal: let the caller look at its stop flag
    throw std::system_error(errno, std::generic_category(), "supervisor: poll");
  }
  for (std::size_t k = 0; k < fds.size(); ++k) {
    if (fds[k].revents != 0) reap(idx[k], false);
  }
}

std::vector<std::size_t> Supervisor::poll() {
  sample_rss();
  reap_ready();
  return take_pending();
}

std::vector<std::size_t> Supervisor::wait_any(std::chrono::milliseconds timeout,
                                              const std::atomic<bool>* stop) {
  const auto deadline = deadline_after(timeout);
  sample_rss();
  reap_ready();
  while (pending_.empty() && !(stop != nullptr && stop->load()) && Clock::now() < deadline) {
    wait_until(deadline, stop);
  }
  return take_pending();
}

bool Supervisor::wait_all(std::chrono::milliseconds timeout) {
  const auto deadline = deadline_after(timeout);
  auto any_running = [&] {
    return std::any_of(children_.begin(), children_.end(),
                       [](const Child& c) { return c.status.state == ChildState::running; });
  };
  reap_ready();
  while (any_running()) {
    if (Clock::now() >= deadline) return false;
    wait_until(deadline, nullptr);
  }
  return true;
}

void Supervisor::signal(std::size_t index, int sig) {
  const Child& c = child(index);
  if (c.status.state != ChildState::running) return;
  send_signal(c.status.pid, sig);
}

void Supervisor::signal_all(int sig) {
  for (std::size_t i = 0; i < children_.size(); ++i) signal(i, sig);
}

void Supervisor::terminate_all(std::chrono::milliseconds grace) {
  std::vector<std::size_t> running;
  for (std::size_t i = 0; i < children_.size(); ++i) {
    if (children_[i].status.state == ChildState::running) running.push_back(i);
  }
  if (running.empty()) return;
  sample_rss(true);

  std::vector<pollfd> fds;
  for (std::size_t i : running) {
    send_signal(children_[i].status.pid, SIGTERM);
    fds.push_back(pollfd{children_[i].pidfd, POLLIN, 0});
  }

  // Wait for the children to end, but do not reap them yet: an unreaped
  // (zombie) leader keeps its pid, and so its process-group id, from being
  // reused, which makes the group-wide SIGKILL below safe.
  const auto deadline = deadline_after(grace);
  while (!fds.empty() && Clock::now() < deadline) {
    const int r = ::poll(fds.data(), static_cast<nfds_t>(fds.size()), poll_timeout_ms(deadline));
    if (r < 0 && errno != EINTR) break;  // cannot wait: go straight to SIGKILL
    std::erase_if(fds, [](const pollfd& p) { return p.revents != 0; });
  }

  // SIGKILL each group: children that ignored SIGTERM, and anything they
  // forked that is still around. Then reap (promptly: SIGKILL cannot be caught).
  for (std::size_t i : running) send_signal(children_[i].status.pid, SIGKILL);
  for (std::size_t i : running) reap(i, true);
}

const ChildStatus& Supervisor::status(std::size_t index) const { return child(index).status; }

std::size_t Supervisor::size() const { return children_.size(); }

std::string Supervisor::describe(std::size_t index) const {
  const Child& c = child(index);
  const std::string& name = c.spec.name;
  switch (c.status.state) {
    case ChildState::not_started: return name + " has not been started";
    case ChildState::running:
      return name + " is running (pid " + std::to_string(c.status.pid) + ")";
    case ChildState::exited:
      if (c.status.exit_code < 0) return name + " exited with unknown status (reaped elsewhere)";
      return name + " exited with status " + std::to_string(c.status.exit_code);
    case ChildState::signaled: {
      const char* text = ::sigdescr_np(c.status.signal);  // thread-safe, unlike strsignal
      std::string out = name + " was killed by signal " + std::to_string(c.status.signal);
      if (text != nullptr) out += std::string(" (") + text + ")";
      if (c.core_dumped) out += ", core dumped";
      return out;
    }
  }
  return name + " is in an unknown state";
}

long Supervisor::peak_rss_kib(std::size_t index) const {
  const Child& c = child(index);
  if (c.status.state == ChildState::running) {
    return std::max(c.peak_rss_kib, read_vmhwm_kib(c.status.pid));
  }
  return c.peak_rss_kib;
}

}  // namespace teleop::launch
