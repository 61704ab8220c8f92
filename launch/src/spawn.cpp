#include "teleop/launch/spawn.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <stdexcept>
#include <string_view>
#include <system_error>

extern char** environ;

namespace teleop::launch {
namespace {

std::string errno_text(int err) { return std::generic_category().message(err); }

// A close-on-exec copy of `fd` numbered >= 3, so that the dup2() calls onto
// 0/1/2 in the child can never clobber one of the descriptors they copy from,
// even when the caller passes 0/1/2 or runs with them closed.
int copy_above_stdio(int fd, const char* what) {
  const int copy = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  if (copy < 0) throw std::runtime_error(std::string(what) + ": " + errno_text(errno));
  return copy;
}

// Everything the child needs between fork and exec, prepared beforehand:
// after fork() in a (possibly multi-threaded) process only async-signal-safe
// calls are allowed, so nothing in exec_child() may allocate.
struct ExecPlan {
  const char* path = nullptr;
  char* const* argv = nullptr;
  char* const* envp = nullptr;
  std::array<int, 3> stdio{-1, -1, -1};
  int err_pipe = -1;  // write end, close-on-exec: EOF in the parent means exec succeeded
  pid_t parent = 0;
  bool own_process_group = false;
  int parent_death_signal = 0;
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
  // The parent does the same setpgid() so it holds as soon as spawn() returns.
  if (plan.own_process_group) ::setpgid(0, 0);
  // If the parent died before prctl() took effect we would never get the
  // signal: our parent is then no longer the pid that forked us.
  if (plan.parent_death_signal != 0) {
    if (::prctl(PR_SET_PDEATHSIG, plan.parent_death_signal) != 0) child_fail(plan, errno);
    if (::getppid() != plan.parent) ::_exit(128 + plan.parent_death_signal);
  }
  for (int fd = 0; fd < 3; ++fd) {
    if (::dup2(plan.stdio[static_cast<std::size_t>(fd)], fd) < 0) child_fail(plan, errno);
  }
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

// This process's environment with `overrides` applied (a later override of
// the same name wins).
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

// fork() with every signal blocked, so the child cannot run one of the
// parent's handlers before it has reset the dispositions.
pid_t fork_and_exec(const ExecPlan& plan) {
  sigset_t all;
  sigset_t old;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &old);
  const pid_t pid = ::fork();
  if (pid == 0) exec_child(plan);
  const int fork_errno = errno;
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  if (pid < 0) throw std::runtime_error("fork: " + errno_text(fork_errno));
  return pid;
}

// Blocks until the child exec'd (EOF on the pipe) or reported why it could
// not; in that case reaps it and throws.
void await_exec(pid_t pid, int err_read, const std::string& exe) {
  int child_errno = 0;
  ssize_t n = 0;
  do {
    n = ::read(err_read, &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    (void)reap_child(pid);
    throw std::runtime_error("exec " + exe + ": " + errno_text(child_errno));
  }
}

}  // namespace

void UniqueFd::reset(int fd) noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

void check_executable(const std::filesystem::path& path) {
  const std::string exe = path.string();
  struct stat st {};
  if (::stat(exe.c_str(), &st) != 0) throw std::runtime_error(exe + ": " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(exe + ": not a regular file");
  if (::access(exe.c_str(), X_OK) != 0) throw std::runtime_error(exe + ": " + errno_text(errno));
}

pid_t spawn(const SpawnSpec& spec) {
  // Checked here so the message is precise (exec would say the same, but
  // only after a process was forked).
  check_executable(spec.executable);
  const std::string exe = spec.executable.string();
  const UniqueFd devnull(::open("/dev/null", O_RDWR | O_CLOEXEC));
  if (devnull.get() < 0) throw std::runtime_error("cannot open /dev/null: " + errno_text(errno));
  const std::array<int, 3> given{spec.stdin_fd, spec.stdout_fd, spec.stderr_fd};
  std::array<UniqueFd, 3> stdio;
  ExecPlan plan;
  for (std::size_t i = 0; i < 3; ++i) {
    stdio[i].reset(copy_above_stdio(given[i] >= 0 ? given[i] : devnull.get(), "fcntl"));
    plan.stdio[i] = stdio[i].get();
  }
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2: " + errno_text(errno));
  const UniqueFd err_read(pipe_fds[0]);
  UniqueFd err_write(pipe_fds[1]);
  err_write.reset(copy_above_stdio(pipe_fds[1], "fcntl"));

  std::vector<std::string> argv_storage{exe};
  argv_storage.insert(argv_storage.end(), spec.args.begin(), spec.args.end());
  std::vector<char*> argv = pointers(argv_storage);
  std::vector<std::string> env_storage = build_environment(spec.env);
  std::vector<char*> envp = pointers(env_storage);
  plan.path = exe.c_str();
  plan.argv = argv.data();
  plan.envp = envp.data();
  plan.err_pipe = err_write.get();
  plan.parent = ::getpid();
  plan.own_process_group = spec.own_process_group;
  plan.parent_death_signal = spec.parent_death_signal;
  rlimit rl{};
  if (::getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    plan.max_fd = static_cast<int>(std::min<rlim_t>(rl.rlim_cur, 1 << 20));
  }

  const pid_t pid = fork_and_exec(plan);
  err_write.reset();
  // EACCES once the child has exec'd: it did it itself then.
  if (spec.own_process_group) ::setpgid(pid, pid);
  await_exec(pid, err_read.get(), exe);
  return pid;
}

int reap_child(pid_t pid) noexcept {
  int wstatus = 0;
  pid_t r = 0;
  do {
    r = ::waitpid(pid, &wstatus, 0);
  } while (r < 0 && errno == EINTR);
  return r < 0 ? -1 : wstatus;
}

}  // namespace teleop::launch
