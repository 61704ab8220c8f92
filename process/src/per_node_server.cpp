#include "teleop/process/per_node_server.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::process {

PerNodeServer::PerNodeServer(const control::FunctionCoordinator& prototype, const Config& config)
    : config_(config),
      chains_(config.n, prototype),
      out_(config.n, prototype.make_output()),
      age_us_(config.n) {
  if (config.n == 0 || config.n > static_cast<std::size_t>(control::kMaxManipulators) ||
      config.n != prototype.manipulators()) {
    throw std::invalid_argument("PerNodeServer: n must match the coordinator's size (1 .. 8)");
  }
  if (!(std::isfinite(config.period_s) && config.period_s > 0.0)) {
    throw std::invalid_argument("PerNodeServer: period_s must be positive");
  }
  if (config.watchdog && !(std::isfinite(config.hold_after_s) && config.hold_after_s > 0.0)) {
    throw std::invalid_argument("PerNodeServer: hold_after_s must be positive");
  }
  period_ns_ = std::llround(config.period_s * 1e9);
  hold_after_ns_ = std::llround(config.hold_after_s * 1e9);
  const int n = static_cast<int>(config.n);
  x_ = control::Vec::Zero(n);
  v_ = control::Vec::Zero(n);
  f_ = control::Vec::Zero(n);
}

bool PerNodeServer::accept(std::size_t i, std::uint64_t tick, double x_m, double v_m_s,
                           double fhat_N, std::int64_t sensor_publish_ns,
                           std::int64_t now_ns) noexcept {
  if (i >= config_.n) return false;
  State& s = states_[i];
  if (s.valid && tick <= s.tick) return false;
  const bool joining = s.valid ? s.joining : tick > 0;
  s = {true, true, joining, tick, x_m, v_m_s, fhat_N, sensor_publish_ns, now_ns};
  suspect_since_[i] = 0;
  return true;
}

bool PerNodeServer::ready() const noexcept {
  for (std::size_t i = 0; i < config_.n; ++i) {
    if (!states_[i].valid) return false;
  }
  return true;
}

PerNodeServer::Served PerNodeServer::serve(std::size_t i, std::int64_t now_ns) noexcept {
  Served r;
  State& me = states_[i];
  me.pending = false;
  r.tick = me.tick;
  r.sensor_publish_ns = me.sensor_ns;

  // Ages by arrival time: the other sites' states are as old as the time
  // since they came, whatever their tick numbers (their clocks are their own).
  std::int64_t worst_ns = 0;  // the oldest stale state
  std::size_t worst = i;
  for (std::size_t j = 0; j < config_.n; ++j) {
    if (j == i) continue;
    const std::int64_t age = now_ns - states_[j].arrived_ns;
    r.other_age_ns = std::max(r.other_age_ns, age);
    if (age <= hold_after_ns_) continue;
    std::int64_t& since = suspect_since_[j];
    if (since == 0) since = now_ns;
    if (now_ns - since >= period_ns_ && age > worst_ns) {
      worst_ns = age;
      worst = j;
    }
  }
  if (config_.n > 1) {
    age_us_[i].add(static_cast<std::uint64_t>(std::max<std::int64_t>(0, r.other_age_ns) / 1000));
    if (r.other_age_ns > period_ns_) ++stale_serves_;
  }

  control::FunctionCoordinator& chain = chains_[i];
  if (!chain_started_[i] && me.joining) {
    // Joining a running system (a restart): take over from where the
    // functions are, without a step.
    chain.begin_reengage(config_.reengage_rate_m_per_s);
    r.joined = true;
  }
  chain_started_[i] = true;
  if (config_.watchdog) {
    const bool stale = worst_ns > 0;
    if (stale && !holding_) {
      holding_ = true;
      ++hold_episodes_;
      r.event = Event::hold_began;
      r.stale_node = worst;
      r.stale_age_ns = worst_ns;
    } else if (!stale && holding_) {
      holding_ = false;
      for (auto& c : chains_) c.begin_reengage(config_.reengage_rate_m_per_s);
      r.event = Event::reengaged;
    }
  }

  // The other nodes' positions predicted to now from their velocity
  // estimates when their newest state is of another tick than node i's:
  // x̃_j = x_j + v_j·(now − arrival of j's state), at most hold_after_s
  // ahead (older HOLDs the system anyway). By arrival time, as the ages
  // above, because the sites' clocks are their own. A site whose state of
  // this period is not in yet would otherwise put v·(its age) into every
  // function that couples them. A state of node i's own tick was sampled
  // with it (one clock, or clocks started together): taken as it is, so
  // that with one plant clock every chain computes the gathered step.
  for (std::size_t j = 0; j < config_.n; ++j) {
    const int jj = static_cast<int>(j);
    const State& sj = states_[j];
    const std::int64_t ahead_ns =
        sj.tick == me.tick ? 0
                           : std::clamp<std::int64_t>(now_ns - sj.arrived_ns, 0, hold_after_ns_);
    x_(jj) = ahead_ns > 0 ? sj.x + sj.v * (static_cast<double>(ahead_ns) * 1e-9) : sj.x;
    v_(jj) = sj.v;
    f_(jj) = sj.f;
  }
  control::CoordinatorOutput& out = out_[i];
  (void)chain.step(static_cast<double>(me.tick) * config_.period_s, x_, v_, f_, out);
  r.accel_m_s2 = out.a(static_cast<int>(i));
  // A singular J(q) gives a = 0: the nodes HOLD where they are.
  r.hold = holding_ || out.singular;
  r.limit_flags = out.limit_flags(i);
  return r;
}

bool PerNodeServer::schedule(const control::OperatorRequest& request, std::uint64_t tick) noexcept {
  // All or none: a request is never applied by some chains only.
  for (const control::FunctionCoordinator& chain : chains_) {
    if (!chain.can_schedule()) return false;
  }
  for (control::FunctionCoordinator& chain : chains_) (void)chain.schedule(request, tick);
  return true;
}

}  // namespace teleop::process
