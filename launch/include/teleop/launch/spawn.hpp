// Starting a child process: the project's one fork + exec, used by the
// supervisor (the system's processes, launch/supervisor.hpp) and by the plot
// (gnuplot). Linux only.
//
// fork + execve rather than posix_spawn: PR_SET_PDEATHSIG and close_range
// have to run between the two. The child
//   * gets spec.stdin_fd / stdout_fd / stderr_fd as 0, 1, 2 (-1: /dev/null);
//   * inherits no other file descriptor (close_range(3, ~0, CLOSE_RANGE_CLOEXEC)
//     right before exec, so even descriptors opened without O_CLOEXEC or by
//     other threads are not leaked);
//   * with own_process_group, runs in its own process group (pgid == pid), so
//     a Ctrl-C on the terminal reaches only the parent, which decides how to
//     stop it (without it, it stays in the parent's group and gets the
//     terminal's signals too);
//   * with parent_death_signal, gets that signal when the parent dies, even
//     by SIGKILL (checked against getppid() for the fork/prctl race). It fires
//     when the *thread* that called spawn() ends, so call it from a thread
//     that lives as long as the child should;
//   * starts with every signal disposition at SIG_DFL and an empty signal
//     mask, whatever the parent ignores, blocks or handles (every signal is
//     blocked across fork(), so none of the parent's handlers runs in the
//     child);
//   * sees the parent's environment plus spec.env (which overrides).
// exec failures (ENOENT, EACCES, ENOEXEC, ...) are reported back through a
// close-on-exec pipe, so spawn() throws instead of leaving a child that exits
// 127 a moment later.
//
// Not real-time safe (forks, allocates).
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace teleop::launch {

// Owns a file descriptor; closes it on scope exit.
class UniqueFd {
 public:
  explicit UniqueFd(int fd = -1) noexcept : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) reset(std::exchange(other.fd_, -1));
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const noexcept { return fd_; }
  void reset(int fd = -1) noexcept;

 private:
  int fd_;
};

struct SpawnSpec {
  std::filesystem::path executable;  // absolute, or relative to the cwd (no PATH search)
  std::vector<std::string> args;     // argv[1..]; argv[0] is the executable path
  std::vector<std::pair<std::string, std::string>> env;  // extra / overridden variables
  // The child's stdin, stdout, stderr: descriptors of the caller (not closed
  // by spawn()), or -1 for /dev/null.
  int stdin_fd = -1;
  int stdout_fd = -1;
  int stderr_fd = -1;
  bool own_process_group = false;
  int parent_death_signal = 0;  // 0: none
};

// Throws std::runtime_error("<path>: <errno text>") unless `path` is a
// regular file this process may execute.
void check_executable(const std::filesystem::path& path);

// Starts the child and returns its pid once it has exec'd. Throws
// std::runtime_error: "<path>: <errno text>" (missing, not a regular file,
// not executable), "exec <path>: <errno text>" (execve failed in the child,
// which is reaped), or naming the call that failed (fork, pipe2, ...).
pid_t spawn(const SpawnSpec& spec);

// Waits for the child `pid` to end and reaps it (EINTR retried). Returns its
// wait status, or -1 when waitpid fails (ECHILD: reaped by someone else).
int reap_child(pid_t pid) noexcept;

}  // namespace teleop::launch
