// Unit tests for teleop::record::TraceWriter (record/src/trace.cpp): the
// block-buffered mode writes the same bytes as the row-by-row one, flush()
// makes rows visible, and interrupted or partial writes lose nothing.
#include "teleop/record/trace.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "shipped_scenarios.hpp"
#include "temp_dir.hpp"
#include "teleop/scenario/scenario.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/builders.hpp"

namespace fs = std::filesystem;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;
using teleop::test::load_shipped;

namespace {

std::vector<record::TickRecord> records(const scenario::Scenario& s, std::uint64_t ticks) {
  std::vector<record::TickRecord> out;
  process::InProcessOptions o;
  o.ticks = ticks;
  process::run_inprocess(s, o, [&](const record::TickRecord& r) { out.push_back(r); });
  return out;
}

std::string contents(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

class TraceTest : public ::testing::Test {
 protected:
  // The bytes of a trace of `rs` written in `mode`.
  std::string written(const scenario::Scenario& s, const std::vector<record::TickRecord>& rs,
                      record::TraceBuffering mode) {
    const fs::path p = dir_ / "written.csv";
    {
      record::TraceWriter w(p, record::make_trace_layout(s), mode);
      for (const auto& r : rs) EXPECT_TRUE(w.write(r));
      w.close();
      EXPECT_TRUE(w.ok());
    }
    return contents(p);
  }
  // Row by row, as the reference.
  std::string per_row(const scenario::Scenario& s, const std::vector<record::TickRecord>& rs) {
    return written(s, rs, record::TraceBuffering::per_row);
  }

  const teleop::test::TempDir dir_{"teleop_test_trace"};
};

}  // namespace

TEST_F(TraceTest, BlocksGiveTheSameBytesAsRowByRow) {
  // Bilateral and general layouts, over several 64 KiB blocks.
  for (const char* name : {"default", "thesis_three_legged"}) {
    SCOPED_TRACE(name);
    const scenario::Scenario s = load_shipped(name);
    const std::vector<record::TickRecord> rs = records(s, 3000);
    const std::string expected = per_row(s, rs);
    ASSERT_GT(expected.size(), 3 * record::TraceWriter::kBlockBytes);
    EXPECT_EQ(written(s, rs, record::TraceBuffering::blocks), expected);
  }
}

TEST_F(TraceTest, PenetrationFollowsContactInBothLayouts) {
  // The contract header (DESIGN.md §4) stays the bilateral layout's prefix;
  // `penetration` comes right after `contact`, and a row of penetration
  // without contact writes contact 0, penetration 1.
  const std::string contract =
      "t,x_m,v_m,x_s,v_s,x_h,x_e,f_op,f_env,fhat_m,fhat_s,i_m,i_s,eps_x,eps_f,contact";
  for (const char* name : {"default", "thesis_three_legged"}) {
    SCOPED_TRACE(name);
    const scenario::Scenario s = load_shipped(name);
    const record::TraceLayout layout = record::make_trace_layout(s);
    const auto& c = layout.columns;
    const auto contact = std::find(c.begin(), c.end(), "contact");
    ASSERT_NE(contact, c.end());
    ASSERT_NE(contact + 1, c.end());
    EXPECT_EQ(*(contact + 1), "penetration");
    const auto at = static_cast<std::size_t>(contact - c.begin());
    std::vector<record::TickRecord> rs = records(s, 2);
    rs[0].contact = false;
    rs[0].penetration = true;
    rs[1].contact = true;
    rs[1].penetration = true;
    const std::string text = per_row(s, rs);
    std::istringstream lines(text);
    std::string header, row0, row1;
    std::getline(lines, header);
    std::getline(lines, row0);
    std::getline(lines, row1);
    if (layout.bilateral) {
      EXPECT_EQ(header.rfind(contract + ",penetration,", 0), 0u) << header;
    }
    const auto field = [](const std::string& row, std::size_t i) {
      std::istringstream in(row);
      std::string f;
      for (std::size_t k = 0; k <= i; ++k) std::getline(in, f, ',');
      return f;
    };
    EXPECT_EQ(field(row0, at), "0");
    EXPECT_EQ(field(row0, at + 1), "1");
    EXPECT_EQ(field(row1, at), "1");
    EXPECT_EQ(field(row1, at + 1), "1");
    // The row has as many fields as the header.
    EXPECT_EQ(std::count(row0.begin(), row0.end(), ','),
              std::count(header.begin(), header.end(), ','));
  }
}

TEST_F(TraceTest, RowsOfABlockAreOnDiskAfterFlushOrOnceTheBlockIsFull) {
  const scenario::Scenario s = load_shipped("default");
  const std::vector<record::TickRecord> rs = records(s, 1000);
  const std::string expected = per_row(s, rs);
  const std::size_t header = expected.find('\n') + 1;
  const fs::path p = dir_ / "blocks.csv";
  record::TraceWriter w(p, record::make_trace_layout(s), record::TraceBuffering::blocks);
  EXPECT_EQ(fs::file_size(p), header);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(w.write(rs[k]));
  EXPECT_EQ(fs::file_size(p), header) << "three rows stay in the block";
  ASSERT_TRUE(w.flush());
  std::string on_disk = contents(p);
  std::size_t end = header;
  for (int k = 0; k < 3; ++k) end = expected.find('\n', end) + 1;
  EXPECT_EQ(on_disk, expected.substr(0, end));
  EXPECT_TRUE(w.flush()) << "nothing new to flush";
  EXPECT_EQ(fs::file_size(p), end);
  // Enough rows for a full block: written without a flush.
  std::size_t k = 3;
  while (k < rs.size() && fs::file_size(p) == end) ASSERT_TRUE(w.write(rs[k++]));
  EXPECT_GE(fs::file_size(p), end + record::TraceWriter::kBlockBytes);
  EXPECT_EQ(contents(p), expected.substr(0, fs::file_size(p)));
  for (; k < rs.size(); ++k) ASSERT_TRUE(w.write(rs[k]));
  w.close();
  EXPECT_TRUE(w.ok());
  EXPECT_EQ(contents(p), expected);
}

TEST_F(TraceTest, RowByRowRowsAreOnDiskAtOnce) {
  const scenario::Scenario s = load_shipped("default");
  const std::vector<record::TickRecord> rs = records(s, 3);
  const std::string expected = per_row(s, rs);
  const fs::path p = dir_ / "rows.csv";
  record::TraceWriter w(p, record::make_trace_layout(s));
  for (const auto& r : rs) ASSERT_TRUE(w.write(r));
  EXPECT_EQ(contents(p), expected);
}

TEST_F(TraceTest, FailedHeaderWriteThrows) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const scenario::Scenario s = load_shipped("default");
  EXPECT_THROW(record::TraceWriter("/dev/full", record::make_trace_layout(s)), std::runtime_error);
}

namespace {
void ignore_signal(int) {}
}  // namespace

TEST_F(TraceTest, InterruptedAndPartialWritesToAPipeLoseNothing) {
  // A slow reader on a FIFO and a stream of signals without SA_RESTART at the
  // writing thread: write(2) returns EINTR or a short count, and both modes
  // must still deliver every byte.
  struct sigaction sa {};
  struct sigaction old {};
  sa.sa_handler = ignore_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  ASSERT_EQ(::sigaction(SIGUSR1, &sa, &old), 0);
  const scenario::Scenario s = load_shipped("default");
  const std::vector<record::TickRecord> rs = records(s, 2000);
  const std::string expected = per_row(s, rs);
  for (const auto mode : {record::TraceBuffering::per_row, record::TraceBuffering::blocks}) {
    SCOPED_TRACE(mode == record::TraceBuffering::blocks ? "blocks" : "per_row");
    const fs::path fifo = dir_ / "fifo";
    fs::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::string got;
    std::thread reader([&] {
      const int fd = ::open(fifo.c_str(), O_RDONLY | O_CLOEXEC);
      ASSERT_GE(fd, 0);
      char chunk[4096];
      for (;;) {
        const ssize_t n = ::read(fd, chunk, sizeof chunk);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        got.append(chunk, static_cast<std::size_t>(n));
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      ::close(fd);
    });
    std::string failure;  // the threads must be joined whatever happens
    std::atomic<bool> writing{true};
    std::thread interrupter;
    try {
      record::TraceWriter w(fifo, record::make_trace_layout(s), mode);
      // The signals start once the FIFO is open (the reader's open() would
      // otherwise wait for ever after an interrupted one here).
      const pthread_t writer_thread = pthread_self();
      interrupter = std::thread([&writing, writer_thread] {
        while (writing.load()) {
          pthread_kill(writer_thread, SIGUSR1);
          std::this_thread::sleep_for(std::chrono::microseconds(300));
        }
      });
      for (const auto& r : rs) EXPECT_TRUE(w.write(r));
      w.close();
      if (!w.ok()) failure = std::strerror(w.error());
    } catch (const std::exception& e) {
      failure = e.what();
    }
    writing = false;
    if (interrupter.joinable()) interrupter.join();
    reader.join();
    EXPECT_EQ(failure, "");
    EXPECT_EQ(got.size(), expected.size());
    EXPECT_TRUE(got == expected);
  }
  ::sigaction(SIGUSR1, &old, nullptr);
}
