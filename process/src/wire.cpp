#include "teleop/process/wire.hpp"

#include <cmath>

namespace teleop::process {

nlohmann::json RejectCounts::to_json() const {
  return {{"non_finite", non_finite},
          {"unknown_manipulator", unknown_manipulator},
          {"stale_or_duplicate", stale_or_duplicate},
          {"foreign_writer", foreign_writer},
          {"implausible", implausible},
          {"total", total()}};
}

bool finite(const msg::SensorSample& s) noexcept {
  return std::isfinite(s.position_m) && std::isfinite(s.applied_current_A);
}
bool finite(const msg::ManipulatorState& s) noexcept {
  return std::isfinite(s.position_m) && std::isfinite(s.velocity_m_s) &&
         std::isfinite(s.fhat_ext_N) && std::isfinite(s.link.e_in_J);
}
bool finite(const msg::AccelerationCommand& c) noexcept {
  return std::isfinite(c.accel_m_s2) && std::isfinite(c.gain_x) && std::isfinite(c.gain_v) &&
         std::isfinite(c.gain_f) && std::isfinite(c.used_x_m) && std::isfinite(c.used_v_m_s) &&
         std::isfinite(c.used_fhat_N) && std::isfinite(c.link.e_in_J);
}
bool finite(const msg::ActuationCommand& a) noexcept { return std::isfinite(a.current_A); }

msg::SensorSample sensor_sample(std::size_t manipulator, std::uint64_t tick, double position_m,
                                double applied_current_A, std::int64_t publish_ns) noexcept {
  msg::SensorSample s{};
  s.manipulator = static_cast<std::uint8_t>(manipulator);
  s.tick = tick;
  s.position_m = position_m;
  s.applied_current_A = applied_current_A;
  s.publish_ns = publish_ns;
  return s;
}

msg::ManipulatorState state_sample(std::size_t manipulator, std::uint64_t tick,
                                   const control::NodeEstimate& e, control::NodeMode mode,
                                   std::int64_t sensor_publish_ns) noexcept {
  msg::ManipulatorState s{};
  s.manipulator = static_cast<std::uint8_t>(manipulator);
  s.tick = tick;
  s.position_m = e.x_m;
  s.velocity_m_s = e.v_m_s;
  s.fhat_ext_N = e.fhat_ext_N;
  s.fhat_dis_N = e.fhat_dis_N;
  s.mode = static_cast<std::uint8_t>(mode);
  s.sensor_publish_ns = sensor_publish_ns;
  return s;
}

msg::AccelerationCommand command_sample(std::size_t manipulator, std::uint64_t tick,
                                        double accel_m_s2, bool hold, std::uint32_t limit_flags,
                                        std::uint32_t coordinator_id,
                                        std::int64_t sensor_publish_ns) noexcept {
  msg::AccelerationCommand c{};
  c.manipulator = static_cast<std::uint8_t>(manipulator);
  c.tick = tick;
  c.accel_m_s2 = accel_m_s2;
  c.mode = hold ? 1 : 0;
  c.limit_flags = limit_flags;
  c.coordinator_id = coordinator_id;
  c.sensor_publish_ns = sensor_publish_ns;
  return c;
}

msg::ActuationCommand actuation_sample(std::size_t manipulator, std::uint64_t tick,
                                       const scenario::NodeActuation& act,
                                       const control::NodeEstimate& e, bool fresh,
                                       const msg::AccelerationCommand* command,
                                       std::int64_t sensor_publish_ns) noexcept {
  msg::ActuationCommand a{};
  a.manipulator = static_cast<std::uint8_t>(manipulator);
  a.tick = tick;
  a.current_A = act.current_A;
  a.mode = static_cast<std::uint8_t>(act.mode);
  a.limit_flags = act.limits;
  a.fresh_command = fresh;
  a.command_tick = command ? command->tick : 0;
  a.accel_m_s2 = act.accel_m_s2;
  a.fhat_ext_N = e.fhat_ext_N;
  a.fhat_dis_N = e.fhat_dis_N;
  a.sensor_publish_ns = sensor_publish_ns;
  return a;
}

scenario::StateCrossing crossing_of(const msg::ManipulatorState& s) noexcept {
  return {s.position_m, s.velocity_m_s, s.fhat_ext_N, s.link.e_in_J};
}

scenario::CommandCrossing crossing_of(const msg::AccelerationCommand& c) noexcept {
  return {c.accel_m_s2,  {c.gain_x, c.gain_v, c.gain_f},
          c.mode == 1,   c.limit_flags,
          c.link.e_in_J, {c.used_x_m, c.used_v_m_s, c.used_fhat_N, 0.0}};
}

msg::AccelerationCommand command_sample(std::size_t manipulator, std::uint64_t tick,
                                        const scenario::CommandCrossing& x,
                                        std::uint32_t coordinator_id,
                                        std::int64_t sensor_publish_ns) noexcept {
  msg::AccelerationCommand c = command_sample(manipulator, tick, x.coupling_m_s2, x.hold_requested,
                                              x.limits, coordinator_id, sensor_publish_ns);
  c.gain_x = x.gains.x;
  c.gain_v = x.gains.v;
  c.gain_f = x.gains.f;
  c.used_x_m = x.used.x_m;
  c.used_v_m_s = x.used.v_m_s;
  c.used_fhat_N = x.used.fhat_N;
  c.link = {true, tick, x.e_in_J};
  return c;
}

msg::NodeLinkFigures node_link_figures(const scenario::NodeEnd::Act& act,
                                       const control::TdpaPort& port) noexcept {
  msg::NodeLinkFigures f{};
  f.has_command = act.command_age_ticks.has_value();
  f.command_age_ticks = act.command_age_ticks.value_or(0);
  f.rx_delay_s = act.rx_delay_s;
  f.energy_J = port.observed();
  f.damping = port.damping();
  f.e_in_J = port.e_in();
  f.e_out_J = port.e_out();
  return f;
}

msg::ActuationCommand safe_actuation(std::size_t manipulator, std::uint64_t tick) noexcept {
  msg::ActuationCommand a{};
  a.manipulator = static_cast<std::uint8_t>(manipulator);
  a.tick = tick;
  a.current_A = 0.0;
  a.mode = static_cast<std::uint8_t>(control::NodeMode::safe);
  return a;
}

msg::FunctionStatus status_sample(std::uint32_t coordinator_id, std::uint64_t tick,
                                  const control::CoordinatorOutput& o) noexcept {
  msg::FunctionStatus fs{};
  fs.coordinator_id = coordinator_id;
  fs.tick = tick;
  const auto f = static_cast<std::size_t>(o.eps.size());
  fs.n = static_cast<std::uint8_t>(f);
  fs.phase = o.phase;
  for (std::size_t j = 0; j < f && j < msg::max_manipulators; ++j) {
    const int jj = static_cast<int>(j);
    fs.eps[j] = o.eps(jj);
    fs.eps_rate[j] = o.eps_rate(jj);
    fs.v[j] = o.v(jj);
    fs.dhat[j] = o.dhat.size() > jj ? o.dhat(jj) : 0.0;
  }
  fs.eps_x = o.eps_x;
  fs.eps_f = o.eps_f;
  fs.singular = o.singular;
  return fs;
}

msg::PlantTruth truth_sample(std::size_t manipulator, std::uint64_t tick,
                             const control::PlantTruthSample& truth, double current_A,
                             const msg::ActuationCommand* a, double latency_us,
                             bool safe) noexcept {
  msg::PlantTruth out{};
  out.manipulator = static_cast<std::uint8_t>(manipulator);
  out.tick = tick;
  out.position_m = truth.x_m;
  out.velocity_m_s = truth.v_m_s;
  out.current_A = current_A;
  out.external_force_N = truth.f_ext_N;
  out.has_operator = truth.has_operator;
  out.x_h_m = truth.op.x_h_m;
  out.f_op_N = truth.op.f_op_N;
  out.has_environment = truth.has_environment;
  out.x_e_m = truth.env.x_e_m;
  out.f_env_N = truth.env.f_env_N;
  out.contact = truth.env.contact;
  out.penetration = truth.env.penetration;
  out.f_hand_N = truth.f_hand_N;
  out.has_load = truth.has_load;
  out.f_load_N = truth.f_load_N;
  out.x_load_m = truth.x_load_m;
  out.v_load_m_s = truth.v_load_m_s;
  out.f_hand_load_N = truth.f_hand_load_N;
  if (a) {
    out.applied_tick = a->tick;
    out.accel_m_s2 = a->accel_m_s2;
    out.fhat_ext_N = a->fhat_ext_N;
    out.fhat_dis_N = a->fhat_dis_N;
    out.node_mode = a->mode;
    out.limit_flags = a->limit_flags;
    out.command_tick = a->command_tick;
    out.link = a->link;
  }
  if (safe) out.node_mode = static_cast<std::uint8_t>(control::NodeMode::safe);
  out.actuation_on_time = latency_us >= 0.0;
  out.latency_us = latency_us >= 0.0 ? latency_us : -1.0;
  return out;
}

control::PlantTruthSample truth_of(const msg::PlantTruth& s) noexcept {
  return {.x_m = s.position_m,
          .v_m_s = s.velocity_m_s,
          .f_ext_N = s.external_force_N,
          .has_operator = s.has_operator,
          .op = {s.x_h_m, s.f_op_N},
          .has_environment = s.has_environment,
          .env = {.x_e_m = s.x_e_m,
                  .f_env_N = s.f_env_N,
                  .contact = s.contact,
                  .penetration = s.penetration},
          .f_hand_N = s.f_hand_N,
          .has_load = s.has_load,
          .f_load_N = s.f_load_N,
          .x_load_m = s.x_load_m,
          .v_load_m_s = s.v_load_m_s,
          .f_hand_load_N = s.f_hand_load_N};
}

}  // namespace teleop::process
