#include "teleop/process/inprocess.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/scenario/builders.hpp"
#include "teleop/scenario/link_ends.hpp"

namespace teleop::process {

using control::kMaxManipulators;
using record::TickRecord;
using scenario::Scenario;

void record_truth_sample(const control::PlantTruthSample& truth, std::size_t global,
                         TickRecord& r) noexcept {
  r.x[global] = truth.x_m;
  r.v[global] = truth.v_m_s;
  if (truth.has_operator) {
    r.has_operator = true;
    r.x_h = truth.op.x_h_m;
    r.f_op = truth.op.f_op_N;
  }
  if (truth.has_environment) {
    r.has_environment = true;
    r.x_e = truth.env.x_e_m;
    r.f_env = truth.env.f_env_N;
    r.contact = truth.env.contact;
    r.penetration = truth.env.penetration;
  }
  r.f_hand[global] = truth.f_hand_N;
  r.f_load[global] = truth.f_load_N;
  if (truth.has_load) {
    r.has_load = true;
    r.x_load = truth.x_load_m;
    r.v_load = truth.v_load_m_s;
    r.f_hand_load = truth.f_hand_load_N;
  }
}

void record_truth(const control::Plant& plant, std::size_t local, std::size_t global, double t_s,
                  TickRecord& r) noexcept {
  record_truth_sample(plant.truth(local, t_s), global, r);
}

namespace {

// A request is scheduled on its tick and applied by that tick's step, as
// the distributed coordinator applies the ones it was sent earlier.
void schedule_due(control::FunctionCoordinator& coordinator,
                  const std::vector<std::pair<std::uint64_t, control::OperatorRequest>>& requests,
                  std::size_t& next, std::uint64_t tick) {
  for (; next < requests.size() && requests[next].first <= tick; ++next) {
    if (!coordinator.schedule(requests[next].second, tick)) {
      throw std::runtime_error("more than " +
                               std::to_string(control::FunctionCoordinator::kMaxScheduled) +
                               " operator requests at tick " + std::to_string(tick));
    }
  }
}

// The nodes of the run, each with its safety layer, its last estimate, the
// command it holds between coordinator ticks and the current it applies.
struct Nodes {
  std::vector<control::NodeController> controllers;
  std::vector<control::NodeSafety> safety;
  std::array<control::NodeEstimate, kMaxManipulators> estimates{};
  std::array<scenario::HeldCommand, kMaxManipulators> held{};
  std::array<double, kMaxManipulators> current{};
  // The graded watchdog's command age at the tick: 0 for a node beside the
  // coordinator (its command is fresh), since the newest arrival across a link.
  std::array<double, kMaxManipulators> watchdog_age{};

  explicit Nodes(const Scenario& s) {
    controllers.reserve(s.manipulators.size());
    safety.reserve(s.manipulators.size());
    for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
      controllers.emplace_back(scenario::node_config(s, i));
      safety.emplace_back(scenario::node_safety_config(s, i));
    }
  }
  std::size_t size() const noexcept { return controllers.size(); }
};

// Every node observes the plant: the coordinator's inputs and the record's estimates.
void observe_all(Nodes& nodes, const control::Plant& plant, control::Vec& x, control::Vec& v,
                 control::Vec& f, TickRecord& r) noexcept {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    // The plant held exactly the commanded current: the applied current
    // the distributed plant reports is the same double.
    const control::NodeEstimate e =
        nodes.controllers[i].observe(plant.measured_position(i), nodes.current[i]);
    nodes.estimates[i] = e;
    const int ii = static_cast<int>(i);
    x(ii) = e.x_m;
    v(ii) = e.v_m_s;
    f(ii) = e.fhat_ext_N;
    r.fhat[i] = e.fhat_ext_N;
    r.fdis[i] = e.fhat_dis_N;
  }
}

// The link (Scenario::link): every manipulator's state crosses to the
// coordinator and its command back, a remote node's through a LinkQueue
// each, with the fate control::link_fate gives the sample, and a node
// beside the coordinator's at once; the ends (scenario/link_ends.hpp) do
// what the distributed processes do with what arrives.
struct Link {
  struct Ends {
    scenario::NodeEnd node;
    std::optional<control::LinkQueue<scenario::StateCrossing>> states;  // remote only
    std::optional<control::LinkQueue<scenario::CommandCrossing>> commands;
  };
  control::LinkConfig config;
  scenario::CoordinatorLinkSide coordinator_side;
  std::vector<Ends> ends;

  explicit Link(const Scenario& s) : config(scenario::link_config(s)), coordinator_side(s) {
    const std::uint64_t depth = control::max_delay_ticks(config);
    ends.reserve(s.manipulators.size());
    for (std::size_t i = 0; i < s.manipulators.size(); ++i) {
      ends.push_back({scenario::NodeEnd(s, i), {}, {}});
      if (s.link->remote[i]) {
        ends.back().states.emplace(depth);
        ends.back().commands.emplace(depth);
      }
    }
  }

  // Tick k: the states cross; the coordinator's inputs become what it has
  // of them, and its guard decides whether the system holds.
  void deliver_states(const Nodes& nodes, std::uint64_t k, double t, control::Vec& x,
                      control::Vec& v, control::Vec& f, control::FunctionCoordinator& coordinator,
                      TickRecord& r) noexcept {
    for (std::size_t i = 0; i < ends.size(); ++i) {
      Ends& e = ends[i];
      const scenario::StateCrossing sample = e.node.state(nodes.estimates[i]);
      scenario::CoordinatorEnd::View view;
      if (e.states) {
        e.states->push(
            sample, k,
            control::link_fate(config, control::to_coordinator, static_cast<std::uint32_t>(i), k));
        const auto d = e.states->take(k);
        view = coordinator_side.receive(i, k, d ? &d->sample : nullptr, d ? d->sent_tick : 0);
      } else {
        view = coordinator_side.receive(i, k, &sample, k);
      }
      const int ii = static_cast<int>(i);
      x(ii) = view.state.x_m;
      v(ii) = view.state.v_m_s;
      f(ii) = view.state.fhat_N;
      r.state_age[i] = view.age_ticks;
      r.rx_state_delay[i] = view.rx_delay_s;
    }
    r.delay_hold = coordinator_side.settle(t, coordinator);
  }

  // Tick k: the coordinator's commands cross to the nodes, which make of
  // them what they act on this tick.
  void deliver_commands(Nodes& nodes, const control::FunctionCoordinator& coordinator,
                        const control::CoordinatorOutput& out, std::uint64_t k, double t,
                        TickRecord& r) noexcept {
    double link_in = 0.0, link_out = 0.0;
    for (std::size_t i = 0; i < ends.size(); ++i) {
      Ends& e = ends[i];
      const scenario::CommandCrossing cmd = coordinator_side.send(i, coordinator, out);
      scenario::NodeEnd::Act act;
      if (e.commands) {
        e.commands->push(cmd, k,
                         control::link_fate(config, control::from_coordinator,
                                            static_cast<std::uint32_t>(i), k));
        const auto d = e.commands->take(k);
        act = e.node.receive(k, t, d ? &d->sample : nullptr, d ? d->sent_tick : 0,
                             nodes.estimates[i]);
      } else {
        act = e.node.receive(k, t, &cmd, k, nodes.estimates[i]);
      }
      nodes.held[i] = act.held;
      nodes.watchdog_age[i] = act.watchdog_age_s;
      r.command_age[i] = act.command_age_ticks.value_or(k + 1);
      r.rx_command_delay[i] = act.rx_delay_s;
      const control::TdpaPort& p = e.node.port();
      r.energy_node[i] = p.observed();
      r.damping_node[i] = p.damping();
      link_in += p.e_in();
      link_out += p.e_out();
    }
    r.energy_link = link_in - link_out;
  }

  template <typename T>
  static InProcessResult::LinkDirectionCounts counts(const control::LinkQueue<T>& q) {
    const auto& c = q.counters();
    return {c.sent, c.lost, c.late, c.superseded, c.delivered, q.arrivals()};
  }
  std::vector<InProcessResult::LinkCounts> result() const {
    std::vector<InProcessResult::LinkCounts> out;
    for (std::size_t i = 0; i < ends.size(); ++i) {
      if (ends[i].states) out.push_back({i, counts(*ends[i].states), counts(*ends[i].commands)});
    }
    return out;
  }
};

// Every node actuates the coordinator's fresh command (age 0) and holds it.
// HOLD is requested where J(q) is singular (a = 0), as the distributed
// coordinator requests it.
void actuate_all(Nodes& nodes, const control::CoordinatorOutput& out, double t, TickRecord& r,
                 const Link* link = nullptr) noexcept {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!link) {  // with a link, Link::deliver_commands set held and watchdog_age
      nodes.held[i] = {out.a(static_cast<int>(i)), out.singular, out.limit_flags(i)};
    }
    const scenario::HeldCommand& h = nodes.held[i];
    const scenario::NodeActuation act =
        scenario::actuate_node(nodes.controllers[i], nodes.safety[i], t, nodes.watchdog_age[i],
                               h.hold_requested, h.accel_m_s2, h.limits, nodes.estimates[i]);
    nodes.current[i] = act.current_A;
    r.current[i] = act.current_A;
    r.accel[i] = act.accel_m_s2;
    r.mode[i] = static_cast<std::uint8_t>(act.mode);
    r.limits[i] = act.limits;
  }
}

// The coordinator's part of tick k's record.
void record_coordinator(const control::CoordinatorOutput& out, std::uint64_t k, double t,
                        TickRecord& r) noexcept {
  r.singular = out.singular;
  for (int j = 0; j < out.eps.size(); ++j) {
    r.eps[static_cast<std::size_t>(j)] = out.eps(j);
    r.dhat[static_cast<std::size_t>(j)] = out.dhat(j);
  }
  r.phase = out.phase;
  r.tick = k;
  r.t_s = t;
  r.eps_x = out.eps_x;
  r.eps_f = out.eps_f;
}

// Inner steps m = 1 … N−1 of the tick at t (step 0, the tick itself, has
// advanced the plant to t + inner): each node observes and actuates its held
// command, m inner periods old, and the plant advances one inner period.
void inner_steps(Nodes& nodes, control::Plant& plant, int steps, double inner_s,
                 double t) noexcept {
  for (int m = 1; m < steps; ++m) {
    const double age = static_cast<double>(m) * inner_s;
    const double tm = t + age;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      nodes.current[i] = scenario::inner_step(nodes.controllers[i], nodes.safety[i], tm,
                                              nodes.watchdog_age[i] + age, nodes.held[i],
                                              plant.measured_position(i), nodes.current[i])
                             .current_A;
    }
    plant.advance(tm, nodes.current.data());
  }
}

}  // namespace

InProcessResult run_inprocess(const Scenario& s, const InProcessOptions& options,
                              const std::function<void(const TickRecord&)>& sink) {
  const std::size_t n = s.manipulators.size();
  const std::unique_ptr<control::Plant> owned =
      scenario::make_plant(s, scenario::all_manipulators(s));
  control::Plant& plant = *owned;
  Nodes nodes(s);
  control::FunctionCoordinator coordinator = scenario::make_coordinator(s);
  control::CoordinatorOutput out = coordinator.make_output();
  const int steps = s.inner_steps();
  const double inner_s = s.inner_period();

  const std::uint64_t total = options.ticks ? options.ticks : s.ticks();
  const std::uint64_t progress_every = total / 100 + 1;
  const int ni = static_cast<int>(n);
  control::Vec x(ni), v(ni), f(ni);
  TickRecord r;
  InProcessResult result;
  std::size_t next_request = 0;
  std::optional<Link> link;
  if (s.link) link.emplace(s);

  for (std::uint64_t k = 0; k < total; ++k) {
    if (options.stop && options.stop->load(std::memory_order_relaxed)) {
      result.interrupted = true;
      break;
    }
    const double t = static_cast<double>(k) * s.period_s;
    observe_all(nodes, plant, x, v, f, r);
    if (link) link->deliver_states(nodes, k, t, x, v, f, coordinator, r);
    schedule_due(coordinator, options.requests, next_request, k);
    coordinator.step(t, x, v, f, out);
    if (out.singular && !result.singular_from) result.singular_from = k;
    result.singular_ticks += out.singular ? 1 : 0;
    if (link) link->deliver_commands(nodes, coordinator, out, k, t, r);
    actuate_all(nodes, out, t, r, link ? &*link : nullptr);
    record_coordinator(out, k, t, r);
    for (std::size_t i = 0; i < n; ++i) record_truth(plant, i, i, t, r);
    sink(r);
    plant.advance(t, nodes.current.data());
    inner_steps(nodes, plant, steps, inner_s, t);
    result.ticks = k + 1;
    if (options.progress && (k + 1) % progress_every == 0) options.progress(k + 1, total);
  }
  if (options.progress) options.progress(result.ticks, total);
  if (link) result.link = link->result();
  return result;
}

}  // namespace teleop::process
