#include "teleop/launch/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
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
#include <string_view>
#include <system_error>
#include <thread>

extern char** environ;

namespace teleop::launch {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string errno_text(int err) { return std::generic_category().message(err); }

// Owns a file descriptor; closes it on scope exit.
class Fd {
 public:
  explicit Fd(int fd = -1) noexcept : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const noexcept { return fd_; }
  void reset() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

// Moves `fd` to a number >= 3 (close-on-exec), so that the dup2() calls onto
// 0/1/2 in the child can never clobber one of the descriptors they copy from,
// even when the launcher runs with stdin/stdout/stderr closed. Returns -1 with
// errno set on failure (and closes `fd`).
int above_stdio(int fd) noexcept {
  if (fd < 0 || fd > 2) return fd;
  const int moved = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return moved;
}

// Everything the child needs between fork and exec, prepared beforehand:
// after fork() in a (possibly multi-threaded) process only async-signal-safe
// calls are allowed, so nothing in exec_child() may allocate.
struct ExecPlan {
  const char* path = nullptr;
  char* const* argv = nullptr;
  char* const* envp = nullptr;
  int devnull = -1;
  int log = -1;
  int err_pipe = -1;  // write end, close-on-exec: EOF in the parent means exec succeeded
  pid_t parent = 0;
  int max_fd = 1024;  // for the close loop if close_range() is unavailable
};

[[noreturn]] void child_fail(const ExecPlan& plan, int err) noexcept {
  // A short write to a pipe of this size is atomic; nothing to do on failure.
  [[maybe_unused]] const ssize_t n = ::write(plan.err_pipe, &err, sizeof err);
  ::_exit(127);
}

// Runs in the child between fork and exec. Async-signal-safe calls only.
[[noreturn]] void exec_child(const ExecPlan& plan) noexcept {
  // The parent blocked every signal around fork(), so none of its handlers can
  // run here. Reset the dispositions first (ignored signals would survive exec,
  // handlers would run parent code in the child), unblock last.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (int s = 1; s < NSIG; ++s) {
    if (s == SIGKILL || s == SIGSTOP) continue;
    ::sigaction(s, &dfl, nullptr);  // EINVAL for libc-reserved signals: harmless
  }

  // Own process group: terminal signals (Ctrl-C) reach only the launcher. The
  // parent does the same setpgid() so it holds as soon as start() returns.
  ::setpgid(0, 0);

  // Die with the launcher. If it died before prctl() took effect we would
  // never get the signal: our parent is then no longer the pid that forked us.
  if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) child_fail(plan, errno);
  if (::getppid() != plan.parent) ::_exit(128 + SIGTERM);

  if (::dup2(plan.devnull, STDIN_FILENO) < 0) child_fail(plan, errno);
  if (::dup2(plan.log, STDOUT_FILENO) < 0) child_fail(plan, errno);
  if (::dup2(plan.log, STDERR_FILENO) < 0) child_fail(plan, errno);

  // No inherited descriptors beyond 0-2, whatever flags they were opened with.
  // Marking them close-on-exec (rather than closing) keeps err_pipe usable
  // until execve() succeeds.
  if (::close_range(3, ~0U, CLOSE_RANGE_CLOEXEC) != 0) {
    for (int fd = 3; fd < plan.max_fd; ++fd) {
      if (fd != plan.err_pipe) ::close(fd);
    }
  }

  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);

  ::execve(plan.path, plan.argv, plan.envp);
  child_fail(plan, errno);
}

// The launcher's environment with `overrides` applied (a later override of the
// same name wins).
std::vector<std::string> build_environment(
    const std::vector<std::pair<std::string, std::string>>& overrides) {
  auto overridden = [&](std::string_view key) {
    return std::any_of(overrides.begin(), overrides.end(),
                       [&](const auto& kv) { return kv.first == key; });
  };
  std::vector<std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string_view entry(*e);
    const auto eq = entry.find('=');
    if (eq != std::string_view::npos && overridden(entry.substr(0, eq))) continue;
    env.emplace_back(entry);
  }
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    const bool superseded =
        std::any_of(overrides.begin() + static_cast<std::ptrdiff_t>(i) + 1, overrides.end(),
                    [&](const auto& kv) { return kv.first == overrides[i].first; });
    if (!superseded) env.push_back(overrides[i].first + "=" + overrides[i].second);
  }
  return env;
}

std::vector<char*> pointers(std::vector<std::string>& strings) {
  std::vector<char*> out;
  out.reserve(strings.size() + 1);
  for (auto& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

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
      while (::waitpid(c.status.pid, nullptr, 0) < 0 && errno == EINTR) {
      }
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
  const std::string exe = spec.executable.string();
  auto fail = [&](const std::string& what) {
    return std::runtime_error("cannot start " + spec.name + ": " + what);
  };

  // Check the executable here so the message is precise (exec would say the
  // same, but only after the log file was created and a process forked).
  struct stat st {};
  if (::stat(exe.c_str(), &st) != 0) throw fail(exe + ": " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) throw fail(exe + ": not a regular file");
  if (::access(exe.c_str(), X_OK) != 0) throw fail(exe + ": " + errno_text(errno));

  std::error_code ec;
  if (spec.log_file.has_parent_path()) {
    fs::create_directories(spec.log_file.parent_path(), ec);
    if (ec) {
      throw fail("cannot create log directory " + spec.log_file.parent_path().string() + ": " +
                 ec.message());
    }
  }
  const Fd log(above_stdio(
      ::open(spec.log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644)));
  if (log.get() < 0) {
    throw fail("cannot open log file " + spec.log_file.string() + ": " + errno_text(errno));
  }
  const Fd devnull(above_stdio(::open("/dev/null", O_RDONLY | O_CLOEXEC)));
  if (devnull.get() < 0) throw fail("cannot open /dev/null: " + errno_text(errno));
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw fail("pipe2: " + errno_text(errno));
  Fd err_read(pipe_fds[0]);
  Fd err_write(above_stdio(pipe_fds[1]));
  if (err_write.get() < 0) throw fail("fcntl: " + errno_text(errno));

  if (c.runs > 0) {
    // Separator so that the runs can be told apart in the shared log.
    const std::string line = "\n===== supervisor: restarting " + spec.name + " at " +
                             local_time_now() + " (start #" + std::to_string(c.runs + 1) +
                             "; previous run: " + describe(index) + ") =====\n";
    [[maybe_unused]] const ssize_t n = ::write(log.get(), line.data(), line.size());
  }

  std::vector<std::string> argv_storage;
  argv_storage.reserve(spec.args.size() + 1);
  argv_storage.push_back(exe);
  argv_storage.insert(argv_storage.end(), spec.args.begin(), spec.args.end());
  std::vector<char*> argv = pointers(argv_storage);
  std::vector<std::string> env_storage = build_environment(spec.env);
  std::vector<char*> envp = pointers(env_storage);

  ExecPlan plan;
  plan.path = exe.c_str();
  plan.argv = argv.data();
  plan.envp = envp.data();
  plan.devnull = devnull.get();
  plan.log = log.get();
  plan.err_pipe = err_write.get();
  plan.parent = ::getpid();
  rlimit rl{};
  if (::getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    plan.max_fd = static_cast<int>(std::min<rlim_t>(rl.rlim_cur, 1 << 20));
  }

  // Block every signal across fork() so the child cannot run one of the
  // launcher's handlers before it has reset the dispositions.
  sigset_t all;
  sigset_t old;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &old);
  const pid_t pid = ::fork();
  if (pid == 0) exec_child(plan);
  const int fork_errno = errno;
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  err_write.reset();
  if (pid < 0) throw fail("fork: " + errno_text(fork_errno));

  ::setpgid(pid, pid);  // EACCES once the child has exec'd: it did it itself then

  // Blocks until the child exec'd (EOF) or reported why it could not.
  int child_errno = 0;
  ssize_t n = 0;
  do {
    n = ::read(err_read.get(), &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
    throw fail("exec " + exe + ": " + errno_text(child_errno));
  }

  // Race-free: the child is ours and unreaped, so `pid` cannot be reused yet.
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  if (pidfd < 0) {
    const int e = errno;
    send_signal(pid, SIGKILL);
    while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
    }
    throw fail("pidfd_open: " + errno_text(e) + " (Linux >= 5.3 required)");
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
    case ChildState::not_started:
      return name + " has not been started";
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
