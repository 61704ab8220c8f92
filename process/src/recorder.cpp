#include "teleop/process/recorder.hpp"

#include "teleop/process/inprocess.hpp"
#include "teleop/process/wire.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

#include <cmath>
#include <thread>

namespace teleop::process {

Recorder::Recorder(Context& ctx, const std::filesystem::path& trace_path)
    : ctx_(ctx),
      topics_(ctx),
      truth_in_(ctx.subscriber, topics_.plant_truth),
      status_in_(ctx.subscriber, topics_.function_status),
      peers_(ctx, Role::recorder, 0),
      trace_(trace_path, record::make_trace_layout(ctx.scenario)),
      metrics_(ctx.scenario, trace_.layout()) {
  try {
    reply_in_.emplace(ctx.subscriber, topics_.control_reply);
  } catch (const std::exception& e) {
    ctx.log->warn("operator requests not recorded: {} (re-run make-pki.sh for the grants)",
                  e.what());
  }
  all_truths_ = (1u << ctx.scenario.manipulators.size()) - 1u;
  peers_.announce(PeerState::ready);
}

void Recorder::take_replies() {
  transport::SampleInfo info;
  msg::ControlReply reply{};
  while (reply_in_ && reply_in_->take(reply, info) > 0) {
    if (!info.valid_data || !reply.accepted || reply.tick >= ctx_.ticks) continue;
    requests_.try_emplace(
        reply.request_id,
        record::AppliedRequest{reply.tick,
                               std::string(reply.text, strnlen(reply.text, sizeof reply.text))});
  }
}

void Recorder::take() {
  const std::size_t n = ctx_.scenario.manipulators.size();
  msg::PlantTruth t{};
  transport::SampleInfo info;
  while (truth_in_.take(t, info) > 0) {
    if (!info.valid_data || t.manipulator >= n || t.tick >= ctx_.ticks || t.tick < next_row_) {
      if (info.valid_data) ++late_or_duplicate_;
      continue;
    }
    Partial& p = pending_[t.tick];
    const std::uint32_t bit = 1u << t.manipulator;
    if (p.truths & bit) {
      ++late_or_duplicate_;
      continue;
    }
    p.truths |= bit;
    record::TickRecord& r = p.record;
    const std::size_t i = t.manipulator;
    r.tick = t.tick;
    r.t_s = static_cast<double>(t.tick) * ctx_.scenario.period_s;
    r.current[i] = t.current_A;
    r.accel[i] = t.accel_m_s2;
    r.fhat[i] = t.fhat_ext_N;
    r.fdis[i] = t.fhat_dis_N;
    r.mode[i] = t.node_mode;
    r.limits[i] = t.limit_flags;
    r.actuation_age[i] = t.tick >= t.applied_tick ? t.tick - t.applied_tick : 0;
    r.command_age[i] = t.tick >= t.command_tick ? t.tick - t.command_tick : 0;
    if (ctx_.scenario.link) record_node_link(t, p);
    record_truth_sample(truth_of(t), i, r);
  }
  take_replies();
  msg::FunctionStatus fs{};
  while (status_in_.take(fs, info) > 0) {
    if (!info.valid_data || fs.tick >= ctx_.ticks || fs.tick < next_row_) {
      if (info.valid_data) ++late_or_duplicate_;
      continue;
    }
    if (fs.n != ctx_.scenario.functions.size() ||
        (!ctx_.scenario.phases.empty() && fs.phase >= ctx_.scenario.phases.size())) {
      ++late_or_duplicate_;  // not this scenario's functions: never recorded
      continue;
    }
    Partial& p = pending_[fs.tick];
    if (p.status) {
      ++late_or_duplicate_;
      continue;
    }
    p.status = true;
    for (std::size_t j = 0; j < fs.n && j < msg::max_manipulators; ++j) {
      p.record.eps[j] = fs.eps[j];
      p.record.dhat[j] = fs.dhat[j];
    }
    p.record.phase = fs.phase;
    p.record.eps_x = fs.eps_x;
    p.record.eps_f = fs.eps_f;
    p.record.singular = fs.singular;
    if (ctx_.scenario.link) {
      for (std::size_t i = 0; i < ctx_.scenario.manipulators.size(); ++i) {
        p.record.state_age[i] = fs.state_age[i];
        p.record.rx_state_delay[i] = fs.rx_delay_state_s[i];
      }
      p.record.delay_hold = fs.delay_hold;
    }
    newest_status_tick_ = std::max(newest_status_tick_, fs.tick);
    any_status_ = true;
  }
}

// A node's link figures, as the in-process run records them (its command's
// age counts from the start of the run before any command came).
void Recorder::record_node_link(const msg::PlantTruth& t, Partial& p) noexcept {
  record::TickRecord& r = p.record;
  const std::size_t i = t.manipulator;
  const msg::NodeLinkFigures& l = t.link;
  r.command_age[i] = l.has_command ? l.command_age_ticks : t.tick + 1;
  r.rx_command_delay[i] = l.rx_delay_s;
  r.energy_node[i] = l.energy_J;
  r.damping_node[i] = l.damping;
  p.port_energy[i] = {l.e_in_J, l.e_out_J};
}

void Recorder::emit(Partial& p) {
  record::TickRecord& r = p.record;
  if (ctx_.scenario.link) {
    // The network's energy: every port's input less its output, summed in
    // manipulator order as in process.
    double in = 0.0, out = 0.0;
    for (std::size_t i = 0; i < ctx_.scenario.manipulators.size(); ++i) {
      in += p.port_energy[i].first;
      out += p.port_energy[i].second;
    }
    r.energy_link = in - out;
  }
  if (p.status) {
    last_eps_ = r.eps;
    last_dhat_ = r.dhat;
    last_eps_x_ = r.eps_x;
    last_eps_f_ = r.eps_f;
    last_phase_ = r.phase;
    last_state_age_ = r.state_age;
    last_delay_hold_ = r.delay_hold;
    last_status_row_ = r.tick;
  } else {
    // The coordinator skipped this tick (realtime): keep its last view; the
    // states it acted on have aged since, and none was delivered.
    ++rows_without_status_;
    r.eps = last_eps_;
    r.dhat = last_dhat_;
    r.eps_x = last_eps_x_;
    r.eps_f = last_eps_f_;
    r.phase = last_phase_;
    const std::uint64_t since = r.tick - std::min(r.tick, last_status_row_);
    for (std::size_t i = 0; i < r.state_age.size(); ++i) {
      r.state_age[i] = last_state_age_[i] + since;
      r.rx_state_delay[i] = std::numeric_limits<double>::quiet_NaN();
    }
    r.delay_hold = last_delay_hold_;
  }
  trace_.write(r);
  metrics_.add(r);
  rows_.fetch_add(1);
}

void Recorder::emit_ready(bool flushing) {
  while (!pending_.empty()) {
    auto it = pending_.begin();
    if (it->first != next_row_) {
      if (!flushing) return;
      // A tick no plant reported (only when flushing an interrupted run).
      next_row_ = it->first;
    }
    Partial& p = it->second;
    if (p.truths != all_truths_) {
      if (!flushing) return;
      ++dropped_incomplete_;
    } else if (!p.status && !flushing && !(any_status_ && newest_status_tick_ > it->first)) {
      return;
    } else {
      emit(p);
    }
    pending_.erase(it);
    ++next_row_;
  }
}

void Recorder::run(const std::atomic<bool>& stop, double drain_s) {
  std::int64_t next_beat = 0;
  std::int64_t plant_finished_at = 0;
  std::uint64_t rows_at_finish = 0;
  while (next_row_ < ctx_.ticks && !stop.load()) {
    // Drained in batches every 10 ms rather than woken per sample: the
    // recorder is off the control path, and on a 2-core host every wake-up
    // it saves is CPU time the control processes get.
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    take();
    emit_ready(false);
    (void)peers_.poll();  // every 10 ms: the heartbeat inbox never fills
    const std::int64_t now = monotonic_ns();
    if (now >= next_beat) {
      peers_.announce(PeerState::running, next_row_);
      next_beat = now + 100'000'000;
      bool finished = false;
      for (const auto& [k, p] : peers_.all()) {
        if (p.owns_clock() && (p.state == PeerState::done || p.state == PeerState::failed)) {
          finished = true;
        }
      }
      if (finished && plant_finished_at == 0) {
        plant_finished_at = now;
        rows_at_finish = next_row_;
      }
      if (plant_finished_at && now - plant_finished_at > static_cast<std::int64_t>(drain_s * 1e9)) {
        if (next_row_ == rows_at_finish) break;  // nothing more is coming
        plant_finished_at = now;
        rows_at_finish = next_row_;
      }
    }
  }
  take();
  emit_ready(true);
  trace_.close();
  peers_.announce(PeerState::done, next_row_);
}

nlohmann::json Recorder::stats() const {
  return {{"rows", rows_.load()},
          {"rows_without_function_status", rows_without_status_},
          {"incomplete_rows_dropped", dropped_incomplete_},
          {"late_or_duplicate_samples", late_or_duplicate_}};
}

std::vector<record::AppliedRequest> Recorder::requests() const {
  std::vector<record::AppliedRequest> out;
  for (const auto& [id, r] : requests_) out.push_back(r);
  // In tick order; requests of one tick in the order the coordinator
  // accepted them (its request ids grow with time, and stable_sort keeps that).
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.tick < b.tick; });
  return out;
}

}  // namespace teleop::process
