// Supervisor tests. Children are /bin/sh -c scripts; each test works in its own
// temporary directory. The tests never sleep to synchronise with a child:
// they block in the supervisor, or on a FIFO the child writes to once it has
// reached the state under test (e.g. after `trap '' TERM`).
#include "teleop/launch/supervisor.hpp"

#include "teleop/launch/spawn.hpp"
#include "teleop/launch/stop_signals.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;
using teleop::launch::ChildSpec;
using teleop::launch::ChildState;
using teleop::launch::Supervisor;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "test_supervisor_XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

ChildSpec sh(const std::string& name, const std::string& script, const fs::path& log) {
  ChildSpec spec;
  spec.name = name;
  spec.executable = "/bin/sh";
  spec.args = {"-c", script};
  spec.log_file = log;
  return spec;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& haystack, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + needle.size())) {
    ++n;
  }
  return n;
}

long elapsed_ms(Clock::time_point since) {
  return static_cast<long>(std::chrono::duration_cast<milliseconds>(Clock::now() - since).count());
}

// A FIFO a child writes one line to once it is ready. wait() blocks (bounded)
// until that line arrives. Opened non-blocking for reading up front, so the
// child's open-for-write never blocks either; on Linux a FIFO that never had a
// writer does not report POLLHUP, so poll() really waits for the data.
class ReadyFifo {
 public:
  explicit ReadyFifo(fs::path path) : path_(std::move(path)) {
    if (::mkfifo(path_.c_str(), 0600) != 0) throw std::runtime_error("mkfifo failed");
    fd_ = ::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error("open fifo failed");
  }
  ~ReadyFifo() { ::close(fd_); }
  ReadyFifo(const ReadyFifo&) = delete;
  ReadyFifo& operator=(const ReadyFifo&) = delete;
  const fs::path& path() const { return path_; }

  // The line written by the child ("" on timeout).
  std::string wait(milliseconds timeout = milliseconds(10000)) {
    std::string got;
    const auto deadline = Clock::now() + timeout;
    while (got.find('\n') == std::string::npos) {
      const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return "";
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(left.count()));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return "";
      char buf[256];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n > 0) got.append(buf, static_cast<std::size_t>(n));
      if (n == 0 && got.empty()) return "";  // writer closed without writing
    }
    return got.substr(0, got.find('\n'));
  }

 private:
  fs::path path_;
  int fd_ = -1;
};

bool process_gone(pid_t pid) { return ::kill(pid, 0) == -1 && errno == ESRCH; }

// Waits (bounded) for a process that is not our child to end; true if it did.
bool wait_foreign_exit(pid_t pid, milliseconds timeout) {
  const int fd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  if (fd < 0) return errno == ESRCH;
  pollfd p{fd, POLLIN, 0};
  int r = 0;
  do {
    r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  } while (r < 0 && errno == EINTR);
  ::close(fd);
  return r > 0;
}

TEST(Supervisor, ExitZeroIsRecordedAndOutputLogged) {
  TempDir dir;
  Supervisor sup;
  const auto i =
      sup.add(sh("hello", "echo out-line; echo err-line >&2; exit 0", dir / "hello.log"));
  EXPECT_EQ(sup.size(), 1u);
  EXPECT_EQ(sup.status(i).state, ChildState::not_started);
  EXPECT_EQ(sup.describe(i), "hello has not been started");
  sup.start(i);
  EXPECT_GT(sup.status(i).pid, 0);
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  EXPECT_EQ(sup.status(i).state, ChildState::exited);
  EXPECT_EQ(sup.status(i).exit_code, 0);
  EXPECT_EQ(sup.status(i).name, "hello");
  EXPECT_NE(sup.status(i).ended_at, Clock::time_point{});
  EXPECT_EQ(sup.describe(i), "hello exited with status 0");
  const std::string log = slurp(dir / "hello.log");
  EXPECT_NE(log.find("out-line"), std::string::npos) << log;
  EXPECT_NE(log.find("err-line"), std::string::npos) << log;
  struct stat st {};
  ASSERT_EQ(::stat((dir / "hello.log").c_str(), &st), 0);
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(st.st_mode & 0777u, 0644u & ~mask);
}

TEST(Supervisor, LogIsAppendedAndDirectoriesCreated) {
  TempDir dir;
  const fs::path log = dir / "logs" / "nested" / "a.log";
  fs::create_directories(log.parent_path());
  { std::ofstream(log) << "previous content\n"; }
  Supervisor sup;
  sup.add(sh("a", "echo new-content", log));
  sup.add(sh("b", "echo b-content", dir / "other" / "b.log"));
  sup.start_all();
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  EXPECT_EQ(slurp(log), "previous content\nnew-content\n");
  EXPECT_EQ(slurp(dir / "other" / "b.log"), "b-content\n");
}

// Adds the child, starts it and waits (bounded) until it has ended.
std::size_t run_to_end(Supervisor& sup, ChildSpec spec) {
  const auto i = sup.add(std::move(spec));
  sup.start(i);
  EXPECT_TRUE(sup.wait_all(milliseconds(20000)));
  return i;
}

TEST(Supervisor, ExitCodeIsDescribed) {
  TempDir dir;
  Supervisor sup;
  const auto i = run_to_end(sup, sh("slave_node", "exit 3", dir / "slave.log"));
  EXPECT_EQ(sup.status(i).state, ChildState::exited);
  EXPECT_EQ(sup.status(i).exit_code, 3);
  EXPECT_EQ(sup.describe(i), "slave_node exited with status 3");
}

TEST(Supervisor, KilledBySignalIsDescribed) {
  TempDir dir;
  Supervisor sup;
  const auto i = sup.add(sh("plant_sim", "exec sleep 30", dir / "plant.log"));
  sup.start(i);
  EXPECT_EQ(sup.describe(i),
            "plant_sim is running (pid " + std::to_string(sup.status(i).pid) + ")");
  sup.signal(i, SIGKILL);
  const auto ended = sup.wait_any(milliseconds(20000));
  ASSERT_EQ(ended, std::vector<std::size_t>{i});
  EXPECT_EQ(sup.status(i).state, ChildState::signaled);
  EXPECT_EQ(sup.status(i).signal, SIGKILL);
  EXPECT_EQ(sup.describe(i), "plant_sim was killed by signal 9 (Killed)");
  sup.signal(i, SIGKILL);  // not running any more: a no-op
}

TEST(Supervisor, ExternalKillIsNoticed) {
  TempDir dir;
  Supervisor sup;
  const auto i = sup.add(sh("victim", "exec sleep 30", dir / "v.log"));
  sup.start(i);
  ASSERT_EQ(::kill(sup.status(i).pid, SIGKILL), 0);
  ASSERT_EQ(sup.wait_any(milliseconds(20000)), std::vector<std::size_t>{i});
  EXPECT_EQ(sup.status(i).state, ChildState::signaled);
  EXPECT_EQ(sup.status(i).signal, 9);
  EXPECT_NE(sup.describe(i).find("signal 9"), std::string::npos);
}

// start() must throw for this spec; returns what() and checks that the
// child was left unstarted.
std::string start_error(const ChildSpec& spec) {
  Supervisor sup;
  const auto i = sup.add(spec);
  std::string what = "(start() did not throw)";
  try {
    sup.start(i);
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  EXPECT_EQ(sup.status(i).state, ChildState::not_started);
  EXPECT_TRUE(sup.poll().empty());
  return what;
}

ChildSpec program(const std::string& name, const fs::path& executable, const fs::path& log) {
  ChildSpec spec;
  spec.name = name;
  spec.executable = executable;
  spec.log_file = log;
  return spec;
}

TEST(Supervisor, MissingExecutableThrowsWithPath) {
  TempDir dir;
  const std::string what = start_error(program("ghost", dir / "no_such_binary", dir / "ghost.log"));
  EXPECT_NE(what.find("ghost"), std::string::npos) << what;
  EXPECT_NE(what.find((dir / "no_such_binary").string()), std::string::npos) << what;
  EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  EXPECT_FALSE(fs::exists(dir / "ghost.log"));
}

TEST(Supervisor, NonExecutableFileThrows) {
  TempDir dir;
  { std::ofstream(dir / "plain.txt") << "not a program\n"; }
  fs::permissions(dir / "plain.txt", fs::perms::owner_read | fs::perms::owner_write);
  const std::string what = start_error(program("plain", dir / "plain.txt", dir / "plain.log"));
  EXPECT_NE(what.find("plain.txt"), std::string::npos) << what;
  EXPECT_NE(what.find("Permission denied"), std::string::npos) << what;
}

TEST(Supervisor, ExecFailureInChildIsReported) {
  // Passes the pre-checks (regular, executable) but execve fails (ENOEXEC):
  // the error must come back from the child through the spawner's pipe.
  TempDir dir;
  { std::ofstream(dir / "garbage") << "\x01\x02 no shebang, no ELF\n"; }
  fs::permissions(dir / "garbage", fs::perms::owner_all);
  const std::string what = start_error(program("garbage", dir / "garbage", dir / "garbage.log"));
  EXPECT_NE(what.find("Exec format error"), std::string::npos) << what;
  EXPECT_NE(what.find("garbage"), std::string::npos) << what;
}

TEST(Supervisor, BadUseThrows) {
  TempDir dir;
  Supervisor sup;
  EXPECT_THROW(sup.status(0), std::out_of_range);
  EXPECT_THROW(sup.start(0), std::out_of_range);
  EXPECT_THROW(sup.add(ChildSpec{}), std::invalid_argument);
  ChildSpec bad_env = sh("x", "true", dir / "x.log");
  bad_env.env = {{"A=B", "c"}};
  EXPECT_THROW(sup.add(bad_env), std::invalid_argument);
  const auto i = sup.add(sh("sleeper", "exec sleep 30", dir / "s.log"));
  sup.start(i);
  EXPECT_THROW(sup.start(i), std::logic_error);
  EXPECT_THROW(sup.restart(i), std::logic_error);
}

TEST(Supervisor, WaitAnyReturnsPromptlyWhenChildEnds) {
  TempDir dir;
  Supervisor sup;
  sup.add(sh("long", "exec sleep 30", dir / "long.log"));
  const auto quick = sup.add(sh("quick", "sleep 0.2; exit 0", dir / "quick.log"));
  sup.start_all();
  const auto t0 = Clock::now();
  const auto ended = sup.wait_any(milliseconds(30000));
  const long ms = elapsed_ms(t0);
  ASSERT_EQ(ended, std::vector<std::size_t>{quick});
  EXPECT_LT(ms, 10000) << "wait_any should return as soon as the child ends";
  EXPECT_EQ(sup.status(quick).state, ChildState::exited);
  EXPECT_EQ(sup.status(0).state, ChildState::running);
}

TEST(Supervisor, WaitAnyReturnsEmptyOnTimeout) {
  TempDir dir;
  Supervisor sup;
  sup.add(sh("long", "exec sleep 30", dir / "long.log"));
  sup.start_all();
  const auto t0 = Clock::now();
  const auto ended = sup.wait_any(milliseconds(300));
  const long ms = elapsed_ms(t0);
  EXPECT_TRUE(ended.empty());
  EXPECT_GE(ms, 300);
  EXPECT_LT(ms, 5000);
  EXPECT_EQ(sup.status(0).state, ChildState::running);
}

TEST(Supervisor, WaitAnyWithoutRunningChildrenStillWaits) {
  // A launcher loop around wait_any must not spin once every child has ended.
  Supervisor sup;
  const auto t0 = Clock::now();
  EXPECT_TRUE(sup.wait_any(milliseconds(150)).empty());
  EXPECT_GE(elapsed_ms(t0), 150);
}

TEST(Supervisor, PollReportsEachEndOnce) {
  TempDir dir;
  Supervisor sup;
  sup.add(sh("a", "exit 0", dir / "a.log"));
  sup.add(sh("b", "exit 1", dir / "b.log"));
  sup.start_all();
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  auto ended = sup.poll();
  std::sort(ended.begin(), ended.end());
  EXPECT_EQ(ended, (std::vector<std::size_t>{0, 1}));
  EXPECT_TRUE(sup.poll().empty());
  EXPECT_TRUE(sup.wait_any(milliseconds(10)).empty());
}

TEST(Supervisor, StopFlagSetByAnotherThreadEndsWaitAnyEarly) {
  TempDir dir;
  Supervisor sup;
  sup.add(sh("long", "exec sleep 30", dir / "long.log"));
  sup.start_all();

  std::atomic<bool> stop{true};
  auto t0 = Clock::now();
  EXPECT_TRUE(sup.wait_any(milliseconds(20000), &stop).empty());
  EXPECT_LT(elapsed_ms(t0), 1000) << "a stop flag that is already set returns at once";

  stop = false;
  std::thread setter([&] {
    std::this_thread::sleep_for(milliseconds(200));  // the stimulus, not synchronisation
    stop = true;
  });
  t0 = Clock::now();
  const auto ended = sup.wait_any(milliseconds(20000), &stop);
  const long ms = elapsed_ms(t0);
  setter.join();
  EXPECT_TRUE(ended.empty());
  EXPECT_TRUE(stop.load());
  EXPECT_LT(ms, 5000);
  EXPECT_EQ(sup.status(0).state, ChildState::running);
}

TEST(Supervisor, StopSignalEndsWaitAnyEarly) {
  // As in the launcher: the stop handlers (launch::StopSignals, here on
  // SIGUSR1) set the stop flag; the child itself sends the signal to us.
  const teleop::launch::StopSignals stop_signals({SIGUSR1});
  TempDir dir;
  {
    Supervisor sup;
    sup.add(sh("signaller", "sleep 0.3; kill -USR1 $PPID; exec sleep 30", dir / "s.log"));
    sup.start_all();
    const auto t0 = Clock::now();
    const auto ended = sup.wait_any(milliseconds(20000), &teleop::launch::stop_flag());
    const long ms = elapsed_ms(t0);
    EXPECT_TRUE(ended.empty());
    EXPECT_TRUE(teleop::launch::stop_requested());
    EXPECT_EQ(teleop::launch::stop_signal(), SIGUSR1);
    EXPECT_LT(ms, 10000);
    EXPECT_EQ(sup.status(0).state, ChildState::running);
  }
}

TEST(Supervisor, TerminateAllKillsChildIgnoringSigterm) {
  TempDir dir;
  ReadyFifo ready(dir / "ready");
  Supervisor sup;
  ChildSpec spec = sh("stubborn", R"sh(trap '' TERM; echo ready > "$FIFO"; exec sleep 30)sh",
                      dir / "stubborn.log");
  spec.env = {{"FIFO", ready.path().string()}};
  const auto i = sup.add(spec);
  sup.start(i);
  ASSERT_EQ(ready.wait(), "ready");

  const auto t0 = Clock::now();
  sup.terminate_all(milliseconds(500));
  const long ms = elapsed_ms(t0);
  EXPECT_EQ(sup.status(i).state, ChildState::signaled);
  EXPECT_EQ(sup.status(i).signal, SIGKILL);
  EXPECT_GE(ms, 500) << "SIGKILL must only come after the grace period";
  EXPECT_LT(ms, 5000);
  EXPECT_TRUE(process_gone(sup.status(i).pid));
  EXPECT_EQ(sup.poll(), std::vector<std::size_t>{i});
}

TEST(Supervisor, TerminateAllIsQuickForCooperativeChildren) {
  TempDir dir;
  Supervisor sup;
  sup.add(sh("a", "exec sleep 30", dir / "a.log"));
  sup.add(sh("b", "exec sleep 30", dir / "b.log"));
  sup.add(sh("done", "exit 0", dir / "done.log"));
  sup.start_all();
  // Let "done" finish on its own first, so terminate_all() meets one child
  // that has already ended (and must leave its status alone).
  ASSERT_EQ(sup.wait_any(milliseconds(20000)), std::vector<std::size_t>{2});
  const auto t0 = Clock::now();
  sup.terminate_all(milliseconds(20000));
  EXPECT_LT(elapsed_ms(t0), 10000);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(sup.status(i).state, ChildState::signaled);
    EXPECT_EQ(sup.status(i).signal, SIGTERM);
    EXPECT_EQ(sup.describe(i), sup.status(i).name + " was killed by signal 15 (Terminated)");
  }
  EXPECT_EQ(sup.status(2).state, ChildState::exited);
  EXPECT_TRUE(sup.wait_all(milliseconds(0)));
}

TEST(Supervisor, TerminateAllAlsoKillsStragglersInTheChildsGroup) {
  // The child forks a helper that ignores SIGTERM, then dies on SIGTERM
  // itself; the helper must not survive terminate_all().
  TempDir dir;
  ReadyFifo ready(dir / "ready");
  Supervisor sup;
  ChildSpec spec =
      sh("parent",
         R"sh(sh -c 'echo $$ > "$GC"; trap "" TERM; echo ready > "$FIFO"; exec sleep 30' &
                         wait)sh",
         dir / "parent.log");
  spec.env = {{"FIFO", ready.path().string()}, {"GC", (dir / "gc.pid").string()}};
  sup.add(spec);
  sup.start_all();
  ASSERT_EQ(ready.wait(), "ready");
  const pid_t gc = static_cast<pid_t>(std::stol(slurp(dir / "gc.pid")));
  ASSERT_GT(gc, 0);
  ASSERT_FALSE(process_gone(gc));

  sup.terminate_all(milliseconds(300));
  EXPECT_EQ(sup.status(0).state, ChildState::signaled);
  EXPECT_EQ(sup.status(0).signal, SIGTERM);
  // Not our child: it is reparented; its end is observable through a pidfd
  // even if the new parent never reaps it.
  EXPECT_TRUE(wait_foreign_exit(gc, milliseconds(10000)));
}

TEST(Supervisor, RestartAppendsToSameLog) {
  TempDir dir;
  Supervisor sup;
  const auto i = run_to_end(sup, sh("flaky", "echo run-output; exit 3", dir / "flaky.log"));
  ASSERT_EQ(sup.poll(), std::vector<std::size_t>{i});
  sup.restart(i);
  EXPECT_EQ(sup.status(i).state, ChildState::running);
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  EXPECT_EQ(sup.poll(), std::vector<std::size_t>{i});
  EXPECT_EQ(sup.status(i).exit_code, 3);

  const std::string log = slurp(dir / "flaky.log");
  EXPECT_EQ(count(log, "run-output"), 2u) << log;
  const auto first = log.find("run-output");
  const auto sep = log.find("restarting flaky");
  const auto second = log.rfind("run-output");
  ASSERT_NE(sep, std::string::npos) << log;
  EXPECT_LT(first, sep);
  EXPECT_LT(sep, second);
  EXPECT_NE(log.find("previous run: flaky exited with status 3"), std::string::npos) << log;
}

TEST(Supervisor, StartDelaysAreHonouredInOrder) {
  // Each child records, in a shared marker file, its name and its kernel start
  // time (/proc/self/stat field 22, clock ticks): fork times, so the order they
  // show does not depend on how quickly each child got scheduled afterwards.
  TempDir dir;
  const fs::path marker = dir / "order.txt";
  const std::string script = R"sh(echo "$NAME $(cut -d' ' -f22 /proc/$$/stat)" >> "$MARKER")sh";
  Supervisor sup;
  const std::vector<std::pair<std::string, int>> order = {
      {"first", 0}, {"second", 200}, {"third", 200}};
  for (const auto& [name, delay] : order) {
    ChildSpec spec = sh(name, script, dir / (name + ".log"));
    spec.env = {{"NAME", name}, {"MARKER", marker.string()}};
    spec.start_delay = milliseconds(delay);
    sup.add(spec);
  }
  const auto t0 = Clock::now();
  sup.start_all();
  EXPECT_GE(elapsed_ms(t0), 400);
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));

  std::map<long long, std::string> by_time;
  std::istringstream lines(slurp(marker));
  std::string name;
  long long ticks = 0;
  while (lines >> name >> ticks) by_time[ticks] = name;
  ASSERT_EQ(by_time.size(), 3u) << slurp(marker);
  std::vector<std::string> names;
  std::vector<long long> times;
  for (const auto& [t, n] : by_time) {
    times.push_back(t);
    names.push_back(n);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"first", "second", "third"}));
  // 200 ms apart at least; allow a tick of rounding on either side.
  const long long min_gap = 200 * ::sysconf(_SC_CLK_TCK) / 1000 - 2;
  EXPECT_GE(times[1] - times[0], min_gap);
  EXPECT_GE(times[2] - times[1], min_gap);
}

TEST(Supervisor, DestructorLeavesNoRunningChild) {
  TempDir dir;
  ReadyFifo ready(dir / "ready");
  std::vector<pid_t> pids;
  const auto t0 = Clock::now();
  {
    Supervisor sup;
    sup.add(sh("polite", "exec sleep 30", dir / "polite.log"));
    ChildSpec stubborn =
        sh("stubborn", R"sh(trap '' TERM; echo ready > "$FIFO"; exec sleep 30)sh", dir / "s.log");
    stubborn.env = {{"FIFO", ready.path().string()}};
    sup.add(stubborn);
    sup.add(sh("finished", "exit 0", dir / "f.log"));
    sup.start_all();
    ASSERT_EQ(ready.wait(), "ready");
    for (std::size_t i = 0; i < sup.size(); ++i) pids.push_back(sup.status(i).pid);
  }
  EXPECT_LT(elapsed_ms(t0), 10000);
  for (pid_t pid : pids) EXPECT_TRUE(process_gone(pid)) << pid;
}

TEST(Supervisor, EnvironmentOverridesAreVisible) {
  TempDir dir;
  ::setenv("TELEOP_SUP_INHERITED", "from-parent", 1);
  ::setenv("TELEOP_SUP_OVERRIDDEN", "old", 1);
  Supervisor sup;
  ChildSpec spec = sh(
      "env",
      R"sh(echo "new=$TELEOP_SUP_NEW over=$TELEOP_SUP_OVERRIDDEN inh=$TELEOP_SUP_INHERITED"; env)sh",
      dir / "env.log");
  spec.env = {{"TELEOP_SUP_NEW", "a value"},
              {"TELEOP_SUP_OVERRIDDEN", "first"},
              {"TELEOP_SUP_OVERRIDDEN", "last"}};
  sup.add(spec);
  sup.start_all();
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  ::unsetenv("TELEOP_SUP_INHERITED");
  ::unsetenv("TELEOP_SUP_OVERRIDDEN");
  const std::string log = slurp(dir / "env.log");
  EXPECT_NE(log.find("new=a value over=last inh=from-parent"), std::string::npos) << log;
  EXPECT_EQ(count(log, "TELEOP_SUP_OVERRIDDEN="), 1u) << log;
}

TEST(Supervisor, PeakRssIsReported) {
  TempDir dir;
  Supervisor sup;
  const auto i = sup.add(sh("rss", "exec sleep 30", dir / "rss.log"));
  EXPECT_EQ(sup.peak_rss_kib(i), 0);
  sup.start(i);
  EXPECT_GT(sup.peak_rss_kib(i), 0);
  sup.poll();  // samples
  sup.terminate_all(milliseconds(5000));
  EXPECT_NE(sup.status(i).state, ChildState::running);
  EXPECT_GT(sup.peak_rss_kib(i), 0) << "the last value must survive the child";
}

TEST(Supervisor, ChildDoesNotInheritDescriptors) {
  TempDir dir;
  const fs::path secret = dir / "secret_descriptor_file";
  { std::ofstream(secret) << "x"; }
  const int fd = ::open(secret.c_str(), O_RDONLY);  // deliberately without O_CLOEXEC
  ASSERT_GE(fd, 0);
  const int high = ::dup2(fd, 100);  // dup2 never sets FD_CLOEXEC either
  ASSERT_EQ(high, 100);

  Supervisor sup;
  sup.add(sh("fds",
             R"sh(for f in /proc/$$/fd/*; do echo "$f -> $(readlink "$f")"; done; echo end)sh",
             dir / "fds.log"));
  sup.start_all();
  ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  ::close(fd);
  ::close(high);

  const std::string log = slurp(dir / "fds.log");
  EXPECT_NE(log.find("end"), std::string::npos) << log;
  EXPECT_EQ(log.find("secret_descriptor_file"), std::string::npos) << log;
  EXPECT_NE(log.find("/fd/0 -> /dev/null"), std::string::npos) << log;
  EXPECT_NE(log.find("/fd/1 -> " + (dir / "fds.log").string()), std::string::npos) << log;
  EXPECT_NE(log.find("/fd/2 -> " + (dir / "fds.log").string()), std::string::npos) << log;
}

TEST(Supervisor, SignalMaskAndDispositionsAreReset) {
  sigset_t block;
  sigset_t old_mask;
  sigemptyset(&block);
  sigaddset(&block, SIGUSR2);
  sigaddset(&block, SIGCHLD);
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, &block, &old_mask), 0);
  struct sigaction ign {};
  struct sigaction old_hup {};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  ASSERT_EQ(::sigaction(SIGHUP, &ign, &old_hup), 0);

  TempDir dir;
  {
    Supervisor sup;
    sup.add(sh("sigs", R"sh(exec grep -E '^Sig(Blk|Ign):' /proc/self/status)sh", dir / "sigs.log"));
    sup.start_all();
    ASSERT_TRUE(sup.wait_all(milliseconds(20000)));
  }
  ::sigaction(SIGHUP, &old_hup, nullptr);
  ::pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);

  const std::string log = slurp(dir / "sigs.log");
  EXPECT_NE(log.find("SigBlk:\t0000000000000000"), std::string::npos) << log;
  EXPECT_NE(log.find("SigIgn:\t0000000000000000"), std::string::npos) << log;
}

TEST(Supervisor, ChildHasItsOwnProcessGroup) {
  TempDir dir;
  Supervisor sup;
  const auto i = sup.add(sh("pg", "exec sleep 30", dir / "pg.log"));
  sup.start(i);
  const pid_t pid = sup.status(i).pid;
  EXPECT_EQ(::getpgid(pid), pid);
  EXPECT_NE(::getpgid(pid), ::getpgrp());
}

// The spawner by itself, as the plot uses it: the caller's descriptors as
// stdout/stderr, and the caller's process group.
TEST(Spawn, GivenDescriptorsAndTheCallersProcessGroup) {
  int out[2];
  ASSERT_EQ(::pipe2(out, O_CLOEXEC), 0);
  teleop::launch::UniqueFd read_end(out[0]);
  teleop::launch::UniqueFd write_end(out[1]);
  teleop::launch::SpawnSpec spec;
  spec.executable = "/bin/sh";
  // Field 5 of /proc/<pid>/stat is the process group.
  spec.args = {"-c",
               "echo to-stdout; echo to-stderr >&2; set -- $(cat /proc/$$/stat); "
               "echo \"group $5\" >&2; exit 4"};
  spec.stdout_fd = write_end.get();
  spec.stderr_fd = write_end.get();
  const pid_t pid = teleop::launch::spawn(spec);
  write_end.reset();
  std::string got;
  char buf[256];
  for (ssize_t n = 0; (n = ::read(read_end.get(), buf, sizeof buf)) != 0;) {
    if (n > 0) got.append(buf, static_cast<std::size_t>(n));
    if (n < 0 && errno != EINTR) break;
  }
  const int status = teleop::launch::reap_child(pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 4);
  EXPECT_NE(got.find("to-stdout\nto-stderr\n"), std::string::npos) << got;
  EXPECT_NE(got.find("group " + std::to_string(::getpgrp()) + "\n"), std::string::npos) << got;
  EXPECT_EQ(teleop::launch::reap_child(pid), -1);  // reaped once only
}

TEST(Supervisor, ChildDiesWithTheLauncher) {
  // A helper process plays the launcher: it starts a child, reports the
  // child's pid, and is then SIGKILLed. PR_SET_PDEATHSIG must end the child.
  TempDir dir;
  int report[2];
  ASSERT_EQ(::pipe2(report, O_CLOEXEC), 0);
  const pid_t helper = ::fork();
  ASSERT_GE(helper, 0);
  if (helper == 0) {
    ::close(report[0]);
    try {
      Supervisor sup;
      sup.add(sh("orphan_candidate", "exec sleep 30", dir / "orphan.log"));
      sup.start_all();
      const pid_t child = sup.status(0).pid;
      if (::write(report[1], &child, sizeof child) != static_cast<ssize_t>(sizeof child)) {
        ::_exit(2);
      }
      while (true) ::pause();  // until SIGKILLed
    } catch (...) {
      ::_exit(1);
    }
  }
  ::close(report[1]);
  pid_t child = 0;
  ssize_t n = 0;
  do {
    n = ::read(report[0], &child, sizeof child);
  } while (n < 0 && errno == EINTR);
  ::close(report[0]);
  ASSERT_EQ(n, static_cast<ssize_t>(sizeof child));
  const int child_fd = static_cast<int>(::syscall(SYS_pidfd_open, child, 0));
  ASSERT_GE(child_fd, 0);

  ASSERT_EQ(::kill(helper, SIGKILL), 0);
  int st = 0;
  ASSERT_EQ(::waitpid(helper, &st, 0), helper);
  pollfd p{child_fd, POLLIN, 0};
  int r = 0;
  do {
    r = ::poll(&p, 1, 10000);
  } while (r < 0 && errno == EINTR);
  ::close(child_fd);
  EXPECT_EQ(r, 1) << "the child outlived its launcher";
  if (r != 1) ::kill(child, SIGKILL);
}

}  // namespace
