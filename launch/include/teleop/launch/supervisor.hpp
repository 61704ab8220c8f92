// Child-process supervisor for the launcher (Linux only): starts the node
// processes (plant_sim, master_node, slave_node, function_coordinator), notices
// when they end, and stops them — never leaving orphans behind.
//
// Each child is started by launch::spawn() (spawn.hpp: fork + execve, no
// inherited descriptors, signal dispositions reset, exec failures reported)
// with
//   * stdin from /dev/null and stdout+stderr appended to spec.log_file
//     (created 0644, parent directories created);
//   * its own process group (pgid == pid), so a Ctrl-C on the terminal
//     reaches only the launcher, which decides how to stop the children;
//   * PR_SET_PDEATHSIG(SIGTERM), so it is terminated when the launcher dies
//     even by SIGKILL;
//   * the launcher's environment plus spec.env (which overrides).
//
// Waiting: one pidfd per running child (pidfd_open, Linux >= 5.3), waited on
// with poll(2). A pidfd becomes readable when its process ends; the child is
// then reaped with waitpid() on its own pid (never waitpid(-1)). This
// was chosen over a SIGCHLD handler / sigtimedwait because it changes no
// process-wide signal state: the program's own SIGINT/SIGTERM handlers, other
// code that spawns and waits for its own children (e.g. the plot's gnuplot),
// and other threads are unaffected. The stop flag given to wait_any() is seen
//   * at once when the setting signal interrupts the poll (EINTR: poll(2) is
//     never restarted, SA_RESTART or not), and
//   * otherwise within kStopCheckInterval, because with a stop flag the poll is
//     done in slices of that length (a flag set by another thread, or a signal
//     delivered to another thread, cannot interrupt it). That is a 20 Hz
//     wake-up while idle, not a busy wait.
//
// Signals sent by signal()/signal_all()/terminate_all() go to the child's
// whole process group (when the child is still its leader), so helpers a
// child forked are stopped with it; terminate_all() ends with SIGKILL to each
// group before reaping, so no group member survives it.
//
// Requirements on the rest of the program:
//   * SIGCHLD must not be SIG_IGN / SA_NOCLDWAIT, and nobody may call
//     waitpid(-1) / wait(): both would reap our children behind our back
//     (such a child is then reported as exited with status -1).
//   * PR_SET_PDEATHSIG fires when the *thread* that forked ends, so call
//     start()/start_all()/restart() from a thread that lives as long as the
//     children should (the main thread).
//
// Thread-safety: none. A Supervisor must be used from one thread (the
// launcher's main loop); different Supervisor objects are independent.
// Not real-time safe (forks, allocates, reads /proc).
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace teleop::launch {

struct ChildSpec {
  std::string name;                  // e.g. "plant_sim": used in messages
  std::filesystem::path executable;  // absolute, or relative to the cwd (no PATH search)
  std::vector<std::string> args;     // argv[1..]; argv[0] is the executable path
  std::filesystem::path log_file;    // stdout+stderr appended here
  std::vector<std::pair<std::string, std::string>> env;  // extra / overridden variables
  std::chrono::milliseconds start_delay{0};  // start_all() sleeps this long before starting it
};

enum class ChildState { not_started, running, exited, signaled };

struct ChildStatus {
  std::string name;
  ChildState state = ChildState::not_started;
  int exit_code = 0;  // valid when state == exited (-1: reaped by someone else)
  int signal = 0;     // valid when state == signaled
  pid_t pid = 0;      // of the current / last run; 0 before the first start
  std::chrono::steady_clock::time_point ended_at{};  // when the end was observed
};

class Supervisor {
 public:
  // Granularity with which wait_any() notices a stop flag that was set without
  // interrupting it (see the header comment).
  static constexpr std::chrono::milliseconds kStopCheckInterval{50};

  Supervisor();
  // terminate_all(2 s): SIGTERM, up to 2 s grace, then SIGKILL; all reaped.
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;
  Supervisor(Supervisor&&) = delete;
  Supervisor& operator=(Supervisor&&) = delete;

  // Registers a child (not started). Returns its index (0, 1, ...).
  std::size_t add(ChildSpec spec);

  // Starts the child now. Throws std::runtime_error naming the child, the path
  // and the errno text if the executable is missing / not executable, the log
  // cannot be opened, or fork/exec fails (the state is then unchanged);
  // std::logic_error if it is running; std::out_of_range for a bad index.
  // Starting a child that has ended is a restart (see restart()).
  void start(std::size_t index);

  // Starts every child that is not running, in index order, sleeping each
  // one's start_delay before starting it. Stops at (and rethrows) the first
  // failure; children started so far keep running.
  void start_all();

  // Non-blocking: reaps the children that ended and returns the indices of
  // all children whose end has not been reported yet (each end is reported
  // exactly once, also if it was reaped by wait_all()/terminate_all()).
  // Also samples the running children's peak RSS.
  std::vector<std::size_t> poll();

  // Like poll(), but blocks up to `timeout` until some child ends or *stop is
  // true. Returns early (possibly empty) when *stop is or becomes true. With no
  // child running it still blocks (nothing can end), so a loop around it
  // never spins.
  std::vector<std::size_t> wait_any(std::chrono::milliseconds timeout,
                                    const std::atomic<bool>* stop = nullptr);

  // Waits up to `timeout` for every started child to end (reaping them; the
  // ends are still reported by the next poll()). True when none is running.
  bool wait_all(std::chrono::milliseconds timeout);

  // Sends `sig` to the child's process group; no-op if the child is not running.
  void signal(std::size_t index, int sig);
  void signal_all(int sig);

  // SIGTERM to every running child's group, wait up to `grace` for them to
  // end, then SIGKILL to every group (stragglers of children that did end
  // included) and reap all. Returns when no child is running.
  void terminate_all(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

  // Starts again a child that has ended, with the same spec; a separator line
  // is appended to its log first. std::logic_error if it is running.
  void restart(std::size_t index);

  // std::out_of_range for a bad index. The reference stays valid until the
  // next add(). ended_at is when the supervisor reaped the child.
  const ChildStatus& status(std::size_t index) const;
  std::size_t size() const;

  // One line: "slave_node exited with status 3", "plant_sim was killed by
  // signal 9 (Killed)", "coordinator is running (pid 1234)",
  // "plant_sim has not been started".
  std::string describe(std::size_t index) const;

  // Peak resident set size in KiB: for a running child VmHWM from
  // /proc/<pid>/status (or the last sample if unreadable); after it ended, the
  // last sample taken by poll()/wait_any()/terminate_all() during the run
  // (at most every kRssSampleInterval, plus one in terminate_all) — so a
  // growth in the child's last quarter second can be missed; the processes
  // report their own peak. 0 if never sampled.
  // (wait4's ru_maxrss is deliberately not used: it includes the launcher's
  // pages the child had mapped between fork and exec, i.e. the launcher's RSS.)
  long peak_rss_kib(std::size_t index) const;

 private:
  struct Child {
    ChildSpec spec;
    ChildStatus status;
    int pidfd = -1;  // valid while running
    int runs = 0;    // number of successful starts
    bool core_dumped = false;
    long peak_rss_kib = 0;
  };

  Child& child(std::size_t index);
  const Child& child(std::size_t index) const;
  void spawn(std::size_t index);  // start()/restart() after their state checks
  // Reaps child `index` if it has ended (block: wait for it). True if reaped.
  bool reap(std::size_t index, bool block);
  // Reaps every child whose pidfd is readable now (non-blocking).
  void reap_ready();
  // Blocks until a running child's pidfd is readable, `deadline`, or *stop
  // (checked every kStopCheckInterval when given); reaps what ended.
  void wait_until(std::chrono::steady_clock::time_point deadline, const std::atomic<bool>* stop);
  // Reads every running child's VmHWM, at most every kRssSampleInterval
  // unless `now` (each read is an open/read/close of /proc).
  void sample_rss(bool now = false);
  std::vector<std::size_t> take_pending();
  static constexpr std::chrono::milliseconds kRssSampleInterval{250};
  std::chrono::steady_clock::time_point last_rss_sample_{};

  std::vector<Child> children_;
  std::vector<std::size_t> pending_;  // ended, not yet reported by poll()/wait_any()
};

}  // namespace teleop::launch
