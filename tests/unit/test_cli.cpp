#include <poll.h>
#include <sched.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/launch/cli.hpp"

namespace launch = teleop::launch;

namespace {

// True when fd has a byte to read now; consumes it.
bool take_wake_byte(int fd) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 0) != 1) return false;
  char byte = 0;
  return ::read(fd, &byte, 1) == 1;
}

extern "C" void other_handler(int) {}

}  // namespace

TEST(StopSignals, SignalSetsFlagSignalAndWakeFdAndHandlersAreRestored) {
  struct sigaction mine {};
  mine.sa_handler = other_handler;
  sigemptyset(&mine.sa_mask);
  struct sigaction before {};
  ASSERT_EQ(::sigaction(SIGUSR1, &mine, &before), 0);
  {
    const launch::StopSignals signals({SIGUSR1});
    EXPECT_FALSE(launch::stop_requested());
    EXPECT_EQ(launch::stop_signal(), 0);
    EXPECT_FALSE(take_wake_byte(signals.wake_fd()));
    EXPECT_THROW(launch::StopSignals second({SIGUSR2}), std::logic_error);
    ASSERT_EQ(std::raise(SIGUSR1), 0);  // handled: the process survives
    EXPECT_TRUE(launch::stop_requested());
    EXPECT_TRUE(launch::stop_flag().load());
    EXPECT_EQ(launch::stop_signal(), SIGUSR1);
    EXPECT_TRUE(take_wake_byte(signals.wake_fd()));
    signals.wake();  // wakes a waiter without a stop request
    EXPECT_TRUE(take_wake_byte(signals.wake_fd()));
  }
  struct sigaction now {};
  ASSERT_EQ(::sigaction(SIGUSR1, nullptr, &now), 0);
  EXPECT_EQ(now.sa_handler, other_handler);
  ::sigaction(SIGUSR1, &before, nullptr);
}

TEST(StopSignals, RequestFromCodeTakesTheSamePath) {
  const launch::StopSignals signals({SIGUSR1});
  EXPECT_FALSE(launch::stop_requested());
  launch::request_stop();
  EXPECT_TRUE(launch::stop_requested());
  EXPECT_EQ(launch::stop_signal(), 0);
  EXPECT_TRUE(take_wake_byte(signals.wake_fd()));
}

// The tools' entry, for the rest of the process: tested in a child process.
TEST(StopSignals, InstallStopSignalsIsForTheWholeProgram) {
  EXPECT_EXIT(
      {
        const std::atomic<bool>& flag = launch::install_stop_signals();
        const bool clear = !flag.load();
        std::raise(SIGINT);
        const bool same = &launch::install_stop_signals() == &flag;
        std::exit(clear && same && flag.load() && launch::stop_signal() == SIGINT
                      ? launch::kExitInterrupted
                      : launch::kExitFailure);
      },
      ::testing::ExitedWithCode(launch::kExitInterrupted), "");
}

TEST(CpuList, SinglesRangesSortedWithoutDuplicates) {
  EXPECT_EQ(launch::parse_cpu_list("0"), (std::vector<int>{0}));
  EXPECT_EQ(launch::parse_cpu_list("3,1"), (std::vector<int>{1, 3}));
  EXPECT_EQ(launch::parse_cpu_list("0-3,6"), (std::vector<int>{0, 1, 2, 3, 6}));
  EXPECT_EQ(launch::parse_cpu_list("2-2,2,1-2"), (std::vector<int>{1, 2}));
}

TEST(CpuList, BadItemsAreNamed) {
  const auto message = [](const std::string& list) {
    try {
      (void)launch::parse_cpu_list(list);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message("").find("empty"), std::string::npos);
  EXPECT_NE(message("0,,1").find("''"), std::string::npos);
  EXPECT_NE(message("a").find("'a'"), std::string::npos);
  EXPECT_NE(message("1-").find("'1-'"), std::string::npos);
  EXPECT_NE(message("-1").find("'-1'"), std::string::npos);
  EXPECT_NE(message("3-1").find("reversed"), std::string::npos);
  EXPECT_NE(message("1024").find("'1024'"), std::string::npos);
  EXPECT_NE(message("0x1").find("'0x1'"), std::string::npos);
}

TEST(CpuList, PinningToTheCurrentSetWorksAndAForeignCpuIsRefused) {
  cpu_set_t before;
  CPU_ZERO(&before);
  ASSERT_EQ(sched_getaffinity(0, sizeof(before), &before), 0);
  std::vector<int> mine;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &before)) mine.push_back(c);
  }
  ASSERT_FALSE(mine.empty());
  EXPECT_NO_THROW(launch::pin_to_cpus({mine.front()}));
  cpu_set_t now;
  CPU_ZERO(&now);
  ASSERT_EQ(sched_getaffinity(0, sizeof(now), &now), 0);
  EXPECT_EQ(CPU_COUNT(&now), 1);
  EXPECT_TRUE(CPU_ISSET(mine.front(), &now));
  try {
    launch::pin_to_cpus({1023});
    ADD_FAILURE() << "CPU 1023 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("may use CPUs " + std::to_string(mine.front())),
              std::string::npos)
        << e.what();
  }
  ASSERT_EQ(sched_setaffinity(0, sizeof(before), &before), 0);
}
