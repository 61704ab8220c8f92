// teleop_bench: the in-process figures of docs/performance.md.
//
//   BM_NodeTick            control::NodeController::observe + actuate (one node tick)
//   BM_CoordinatorStep     control::FunctionCoordinator::step, scenarios/default.yaml (n = 2)
//   BM_PlantAdvance        control::PlantSimulator::advance, default.yaml (2 manipulators,
//                          operator + environment, its plant_substeps)
//   BM_CoordinatorStepN/n  the coordinator step for n manipulators: a translation row of
//                          ones plus difference rows x1 − xi, smc controllers
//   BM_InprocessLoop/ticks process::run_inprocess over default.yaml with a no-op sink
//
// Every step benchmark counts global operator new calls, both over a
// verification pass before timing and over the timed loop itself, and fails
// (SkipWithError) if the step allocated. The scenario is
// $TELEOP_BENCH_SCENARIO or <source>/scenarios/default.yaml.
#include <benchmark/benchmark.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <new>
#include <numbers>
#include <string>
#include <vector>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/node_controller.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/scenario/scenario.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/scenario/builders.hpp"

// ---- allocation counting (as tests/unit/alloc_counter.hpp) -----------------
// The replacements pair malloc with free on purpose; GCC 12 sees new/free
// after inlining and would warn at every delete in this file.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

namespace ctl = teleop::control;
namespace scenario = teleop::scenario;
namespace record = teleop::record;
namespace process = teleop::process;

long allocations() { return g_allocations.load(std::memory_order_relaxed); }

// Runs `step` 10000 times as a verification pass, then as the timed loop,
// and fails the benchmark if either allocated.
template <class Step>
void time_without_allocations(benchmark::State& state, Step&& step) {
  const long c0 = allocations();
  for (int i = 0; i < 10000; ++i) step();
  const long in_check = allocations() - c0;
  const long l0 = allocations();
  for (auto _ : state) step();
  const long in_loop = allocations() - l0;
  state.counters["allocations"] = static_cast<double>(in_check + in_loop);
  if (in_check + in_loop != 0) {
    const std::string msg = "the step allocated: " + std::to_string(in_check) +
                            " allocations in the check pass, " + std::to_string(in_loop) +
                            " in the timed loop";
    state.SkipWithError(msg.c_str());
  }
}

const scenario::Scenario& bench_scenario() {
  static const scenario::Scenario s = [] {
    const char* env = std::getenv("TELEOP_BENCH_SCENARIO");
    const std::string path =
        env && *env ? std::string(env) : std::string(TELEOP_SOURCE_DIR) + "/scenarios/default.yaml";
    return scenario::load_scenario(path);
  }();
  return s;
}

// Inputs that look like a run (a 5 cm sine and its derivative), precomputed
// so the timed loops do not measure std::sin.
constexpr std::size_t kTable = 4096;
constexpr std::size_t kMask = kTable - 1;
struct Inputs {
  std::array<double, kTable> x{};
  std::array<double, kTable> v{};
  std::array<double, kTable> f{};
  std::array<double, kTable> a{};
};
const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs t;
    for (std::size_t k = 0; k < kTable; ++k) {
      const double ph =
          2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(kTable);
      t.x[k] = 0.05 * std::sin(ph);
      t.v[k] = 0.05 * std::cos(ph);
      t.f[k] = 2.0 * std::sin(3.0 * ph);
      t.a[k] = 10.0 * std::cos(2.0 * ph);
    }
    return t;
  }();
  return in;
}

// ---- node -------------------------------------------------------------------

void BM_NodeTick(benchmark::State& state) {
  ctl::NodeController node(scenario::node_config(bench_scenario(), 0));
  const Inputs& in = inputs();
  double current = 0.0;
  std::size_t k = 0;
  const auto tick = [&] {
    const ctl::NodeEstimate e = node.observe(in.x[k & kMask], current);
    benchmark::DoNotOptimize(e);
    current = node.actuate(in.a[k & kMask]);
    benchmark::DoNotOptimize(current);
    ++k;
  };
  time_without_allocations(state, tick);
}
BENCHMARK(BM_NodeTick);

// ---- coordinator ------------------------------------------------------------

void run_coordinator(benchmark::State& state, ctl::FunctionCoordinator& coordinator,
                     double period_s) {
  const int n = static_cast<int>(coordinator.manipulators());
  ctl::CoordinatorOutput out = coordinator.make_output();
  ctl::Vec x(n), v(n), f(n);
  const Inputs& in = inputs();
  std::size_t k = 0;
  const auto step = [&] {
    for (int i = 0; i < n; ++i) {
      const std::size_t j = (k + 97 * static_cast<std::size_t>(i)) & kMask;
      x(i) = in.x[j];
      v(i) = in.v[j];
      f(i) = in.f[j];
    }
    const bool ok = coordinator.step(static_cast<double>(k) * period_s, x, v, f, out);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(out.a.data());
    benchmark::ClobberMemory();
    ++k;
  };
  time_without_allocations(state, step);
  state.counters["n"] = n;
}

void BM_CoordinatorStep(benchmark::State& state) {
  ctl::FunctionCoordinator coordinator = scenario::make_coordinator(bench_scenario());
  run_coordinator(state, coordinator, bench_scenario().period_s);
}
BENCHMARK(BM_CoordinatorStep);

// n manipulators: translation x1 + … + xn (a small sine reference) and the
// differences x1 − xi, i = 2…n (held at zero), all smc (C 40, D 100) —
// the same rows bench/benchtool.py writes into the scaling scenarios.
std::vector<ctl::FunctionConfig> scaling_functions(std::size_t n) {
  std::vector<ctl::FunctionConfig> rows;
  ctl::ControllerConfig smc;
  smc.type = ctl::ControllerType::smc;
  smc.C = 40.0;
  smc.D = 100.0;
  smc.limit = 1.0e4;
  ctl::FunctionConfig tr;
  tr.name = "translation";
  tr.kind = ctl::FunctionKind::position;
  tr.coefficients.assign(n, 1.0);
  tr.reference = ctl::sine_signal(0.0, 0.01, 1.0);
  tr.controller = smc;
  rows.push_back(tr);
  for (std::size_t i = 1; i < n; ++i) {
    ctl::FunctionConfig d;
    d.name = "difference_1_" + std::to_string(i + 1);
    d.kind = ctl::FunctionKind::position;
    d.coefficients.assign(n, 0.0);
    d.coefficients[0] = 1.0;
    d.coefficients[i] = -1.0;
    d.reference = ctl::constant_signal(0.0);
    d.controller = smc;
    rows.push_back(d);
  }
  return rows;
}

void BM_CoordinatorStepN(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  ctl::FunctionCoordinator coordinator(scaling_functions(n), n, 0.001);
  run_coordinator(state, coordinator, 0.001);
}
BENCHMARK(BM_CoordinatorStepN)->Arg(2)->Arg(3)->Arg(4)->Arg(8);

// ---- plant ------------------------------------------------------------------

void BM_PlantAdvance(benchmark::State& state) {
  const scenario::Scenario& s = bench_scenario();
  ctl::PlantSimulator plant(scenario::plant_config(s, scenario::all_manipulators(s)));
  const Inputs& in = inputs();
  std::array<double, ctl::kMaxManipulators> currents{};
  std::size_t k = 0;
  const std::size_t n = plant.size();
  const auto step = [&] {
    // Restart every 2^16 periods so the open-loop state stays in range.
    if ((k & 0xFFFF) == 0) plant.reset();
    for (std::size_t i = 0; i < n; ++i) currents[i] = 0.1 * in.a[(k + 131 * i) & kMask];
    plant.advance(static_cast<double>(k & 0xFFFF) * s.period_s, currents.data());
    benchmark::DoNotOptimize(plant.position(0));
    ++k;
  };
  time_without_allocations(state, step);
  state.counters["manipulators"] = static_cast<double>(n);
  state.counters["substeps"] = s.plant_substeps;
}
BENCHMARK(BM_PlantAdvance);

// ---- the whole in-process loop without a trace ------------------------------

// The run's ticks per second and its allocations per tick (the difference
// between a run of 2000 ticks and one of 1000: the set-up allocates, the
// loop must not).
void inprocess_loop(benchmark::State& state, const scenario::Scenario& s) {
  process::InProcessOptions options;
  options.ticks = static_cast<std::uint64_t>(state.range(0));
  const std::function<void(const record::TickRecord&)> sink = [](const record::TickRecord& r) {
    benchmark::DoNotOptimize(&r);
  };
  process::InProcessOptions probe;
  probe.ticks = 1000;
  long a0 = allocations();
  (void)process::run_inprocess(s, probe, sink);
  const long short_run = allocations() - a0;
  probe.ticks = 2000;
  a0 = allocations();
  (void)process::run_inprocess(s, probe, sink);
  const long long_run = allocations() - a0;
  const double per_tick = static_cast<double>(long_run - short_run) / 1000.0;

  std::uint64_t ticks = 0;
  for (auto _ : state) {
    const process::InProcessResult r = process::run_inprocess(s, options, sink);
    ticks += r.ticks;
  }
  state.counters["ticks_per_second"] =
      benchmark::Counter(static_cast<double>(ticks), benchmark::Counter::kIsRate);
  state.counters["ticks"] = static_cast<double>(options.ticks);
  state.counters["allocations_per_tick"] = per_tick;
}

void BM_InprocessLoop(benchmark::State& state) { inprocess_loop(state, bench_scenario()); }
BENCHMARK(BM_InprocessLoop)->Arg(60000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same over default_delayed.yaml's link (25 ms one way, TDPA): what the
// link's queues, ends and ports cost a tick, beside BM_InprocessLoop.
void BM_InprocessLinkLoop(benchmark::State& state) {
  static const scenario::Scenario s =
      scenario::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/scenarios/default_delayed.yaml");
  inprocess_loop(state, s);
}
BENCHMARK(BM_InprocessLinkLoop)->Arg(30000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
