// Run metrics for summary.json (DESIGN.md §4), accumulated tick by tick so a
// run of any length needs O(1) memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "teleop/record/trace.hpp"

namespace teleop::record {

struct Metrics {
  std::uint64_t ticks = 0;
  bool finite = true;
  // Bilateral figures over t ≥ settle_s (nullopt when not bilateral / no contact).
  std::optional<double> position_error_rms_m;
  std::optional<double> position_error_max_m;
  std::optional<double> master_motion_p2p_m;
  std::optional<double> force_error_rms_N;
  std::optional<double> peak_contact_force_N;
  std::optional<double> contact_fraction;
  std::optional<double> rfob_error_rms_N;
};

class MetricsAccumulator {
 public:
  MetricsAccumulator(const TraceLayout& layout, double settle_s);
  void add(const TickRecord& r) noexcept;
  Metrics result() const;

 private:
  TraceLayout layout_;
  double settle_s_;
  std::uint64_t ticks_ = 0;
  bool finite_ = true;
  std::uint64_t settled_ = 0;
  std::uint64_t contact_ = 0;
  double pos_sq_ = 0.0;
  double pos_max_ = 0.0;
  double xm_min_ = 0.0;
  double xm_max_ = 0.0;
  double force_sq_ = 0.0;
  double rfob_sq_ = 0.0;
  double peak_force_ = 0.0;
};

// Builds the summary object: the §4 keys, plus ratios of the errors to the
// motion / peak force they are judged against, plus `extra` merged in.
nlohmann::json make_summary(const Scenario& scenario, const std::string& mode,
                            const Metrics& metrics, double wall_time_s,
                            const nlohmann::json& extra = nlohmann::json::object());

// Writes JSON atomically (temporary file in the same directory, then rename).
void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value);

}  // namespace teleop::record
