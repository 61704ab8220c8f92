#include "teleop/launch/cli.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cstdio>
#include <stdexcept>
#include <string_view>
#include <system_error>

namespace teleop::launch {

void add_link_options(CLI::App& app, std::string& link_spec, std::string& delay_compensation) {
  app.add_option("--link", link_spec,
                 "put a link between the sites (or change the scenario's): comma-separated "
                 "KEY=VALUE of delay_s, jitter_s, loss, seed, own_state_correction "
                 "(docs/scenarios.md, \"The link\"); every process of a run must get the same");
  app.add_option("--delay-compensation", delay_compensation,
                 "none or tdpa, instead of the scenario's delay_compensation")
      ->check(CLI::IsMember({"none", "tdpa"}));
}

ProgressBar::ProgressBar(std::string label)
    : label_(std::move(label)), enabled_(::isatty(STDERR_FILENO) == 1) {}

void ProgressBar::update(std::uint64_t done, std::uint64_t total) {
  if (!enabled_ || total == 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && done < total && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  drawn_ = true;
  constexpr int kWidth = 40;
  const double frac = static_cast<double>(done) / static_cast<double>(total);
  const int fill = static_cast<int>(frac * kWidth);
  std::string bar(static_cast<std::size_t>(fill), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %5.1f%% (%llu/%llu ticks)", label_.c_str(), bar.c_str(),
               100.0 * frac, static_cast<unsigned long long>(done),
               static_cast<unsigned long long>(total));
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (enabled_ && drawn_) {
    std::fputc('\n', stderr);
    drawn_ = false;
  }
}

void prepare_output_dir(const std::filesystem::path& dir, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw std::runtime_error(dir.string() + " exists and is not a directory");
    }
    if (!force) {
      throw std::runtime_error("output directory " + dir.string() +
                               " already exists (use --force to overwrite it)");
    }
    for (const char* name : {"trace.csv", "summary.json", "plot.png", "events.jsonl"}) {
      fs::remove(dir / name, ec);
    }
    fs::remove_all(dir / "logs", ec);
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
}

namespace {

int parse_cpu(std::string_view text, std::string_view item) {
  int v = -1;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || v < 0 ||
      v >= CPU_SETSIZE) {
    throw std::invalid_argument("CPU list: '" + std::string(item) + "' is not a CPU number (0.." +
                                std::to_string(CPU_SETSIZE - 1) + ") or a range a-b");
  }
  return v;
}

}  // namespace

std::vector<int> parse_cpu_list(const std::string& list) {
  if (list.empty()) throw std::invalid_argument("CPU list is empty (example: 0 or 0,1 or 0-3)");
  std::vector<int> cpus;
  std::string_view rest(list);
  for (;;) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const std::size_t dash = item.find('-');
    if (dash == std::string_view::npos) {
      cpus.push_back(parse_cpu(item, item));
    } else {
      const int lo = parse_cpu(item.substr(0, dash), item);
      const int hi = parse_cpu(item.substr(dash + 1), item);
      if (hi < lo)
        throw std::invalid_argument("CPU list: range '" + std::string(item) + "' is reversed");
      for (int c = lo; c <= hi; ++c) cpus.push_back(c);
    }
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

void pin_to_cpus(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) CPU_SET(c, &set);
  if (sched_setaffinity(0, sizeof(set), &set) == 0) return;
  const int err = errno;
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  std::string have;
  if (sched_getaffinity(0, sizeof(allowed), &allowed) == 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c) {
      if (CPU_ISSET(c, &allowed)) have += (have.empty() ? "" : ",") + std::to_string(c);
    }
  }
  std::string want;
  for (int c : cpus) want += (want.empty() ? "" : ",") + std::to_string(c);
  throw std::runtime_error("cannot run on CPUs " + want + " (" + std::strerror(err) +
                           "); this process may use CPUs " + have);
}

}  // namespace teleop::launch
