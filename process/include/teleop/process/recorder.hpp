// The recorder: subscribes to PlantTruth (every manipulator, from one or
// several plant_sims) and FunctionStatus, joins them by tick and streams
// trace.csv rows in tick order with the same layout and the same values as
// the in-process simulator, accumulating the summary metrics as it goes.
//
// A PlantTruth sample carries what the plant applied at tick k together
// with the node's estimates and reference that produced it, so a row needs
// only the n truths and the coordinator's status of the same tick.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/process/common.hpp"
#include "teleop/process/peers.hpp"
#include "teleop/process/topics.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/record/trace.hpp"

namespace teleop::process {

class Recorder {
 public:
  Recorder(Context& ctx, const std::filesystem::path& trace_path);

  // Records until every tick of the run is written, `stop` is set, or the
  // plant reports done/failed and nothing more arrives for `drain_s`. Then
  // writes out what is complete, in order. Call once, from one thread.
  void run(const std::atomic<bool>& stop, double drain_s = 2.0);

  std::uint64_t rows() const noexcept { return rows_.load(); }
  record::Metrics metrics() const { return metrics_.result(); }
  // Recorder counters for summary.json.
  nlohmann::json stats() const;
  bool trace_ok() const noexcept { return trace_.ok(); }
  // Each peer's clock offset (Peers::clock_offsets_json), for the report.
  nlohmann::json clock_offsets() const { return peers_.clock_offsets_json(); }
  // The operator requests the coordinator accepted (its replies), in tick
  // order, once each (a hot standby's reply to the same request is the same).
  std::vector<record::AppliedRequest> requests() const;

 private:
  struct Partial {
    record::TickRecord record;
    std::uint32_t truths = 0;  // bit per manipulator
    bool status = false;
    // With a link: each node's TDPA port's input and output energy.
    std::array<std::pair<double, double>, control::kMaxManipulators> port_energy{};
  };
  void record_node_link(const msg::PlantTruth& truth, Partial& partial) noexcept;
  void take();
  void take_replies();
  void emit_ready(bool flushing);
  void emit(Partial& p);

  Context& ctx_;
  Topics topics_;
  transport::Reader<msg::PlantTruth> truth_in_;
  transport::Reader<msg::FunctionStatus> status_in_;
  std::optional<transport::Reader<msg::ControlReply>> reply_in_;  // none: not granted
  std::map<std::uint64_t, record::AppliedRequest> requests_;      // by request id
  Peers peers_;
  record::TraceWriter trace_;
  record::MetricsAccumulator metrics_;
  std::map<std::uint64_t, Partial> pending_;
  std::uint64_t next_row_ = 0;
  std::atomic<std::uint64_t> rows_{0};
  std::uint32_t all_truths_ = 0;
  std::uint64_t newest_status_tick_ = 0;
  bool any_status_ = false;
  std::array<double, control::kMaxManipulators> last_eps_{};
  std::array<double, control::kMaxManipulators> last_dhat_{};
  double last_eps_x_ = 0.0, last_eps_f_ = 0.0;
  std::uint8_t last_phase_ = 0;
  std::array<std::uint64_t, control::kMaxManipulators> last_state_age_{};
  bool last_delay_hold_ = false;
  std::uint64_t last_status_row_ = 0;
  std::uint64_t rows_without_status_ = 0;
  std::uint64_t dropped_incomplete_ = 0;
  std::uint64_t late_or_duplicate_ = 0;
};

}  // namespace teleop::process
