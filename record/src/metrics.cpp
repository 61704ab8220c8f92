#include "teleop/record/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace teleop::record {

MetricsAccumulator::MetricsAccumulator(const TraceLayout& layout, double settle_s)
    : layout_(layout), settle_s_(settle_s) {}

void MetricsAccumulator::add(const TickRecord& r) noexcept {
  ++ticks_;
  const std::size_t n = layout_.n;
  bool fin = std::isfinite(r.t_s) && std::isfinite(r.eps_x) && std::isfinite(r.eps_f);
  for (std::size_t i = 0; i < n; ++i) {
    fin = fin && std::isfinite(r.x[i]) && std::isfinite(r.v[i]) && std::isfinite(r.fhat[i]) &&
          std::isfinite(r.fdis[i]) && std::isfinite(r.current[i]) && std::isfinite(r.accel[i]) &&
          std::isfinite(r.eps[i]);
  }
  fin = fin && (!r.has_operator || (std::isfinite(r.x_h) && std::isfinite(r.f_op)));
  fin = fin && (!r.has_environment || (std::isfinite(r.x_e) && std::isfinite(r.f_env)));
  finite_ = finite_ && fin;

  if (r.has_environment) peak_force_ = std::max(peak_force_, std::abs(r.f_env));
  if (!layout_.bilateral || r.t_s < settle_s_) return;

  const double xm = r.x[layout_.master];
  const double xs = r.x[layout_.slave];
  const double e = xm - xs;
  if (settled_ == 0) {
    xm_min_ = xm_max_ = xm;
  }
  ++settled_;
  pos_sq_ += e * e;
  pos_max_ = std::max(pos_max_, std::abs(e));
  xm_min_ = std::min(xm_min_, xm);
  xm_max_ = std::max(xm_max_, xm);
  if (r.contact) {
    ++contact_;
    const double fe = (r.has_operator ? r.f_op : 0.0) + r.f_env;
    force_sq_ += fe * fe;
    const double re = r.fhat[layout_.slave] - r.f_env;
    rfob_sq_ += re * re;
  }
}

Metrics MetricsAccumulator::result() const {
  Metrics m;
  m.ticks = ticks_;
  m.finite = finite_;
  if (layout_.bilateral && settled_ > 0) {
    const auto settled = static_cast<double>(settled_);
    m.position_error_rms_m = std::sqrt(pos_sq_ / settled);
    m.position_error_max_m = pos_max_;
    m.master_motion_p2p_m = xm_max_ - xm_min_;
    m.contact_fraction = static_cast<double>(contact_) / settled;
    m.peak_contact_force_N = peak_force_;
    if (contact_ > 0) {
      const auto c = static_cast<double>(contact_);
      m.force_error_rms_N = std::sqrt(force_sq_ / c);
      m.rfob_error_rms_N = std::sqrt(rfob_sq_ / c);
    }
  }
  return m;
}

namespace {

nlohmann::json opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json ratio(const std::optional<double>& num, const std::optional<double>& den) {
  if (!num || !den || *den <= 0.0) return nullptr;
  return *num / *den;
}

}  // namespace

nlohmann::json make_summary(const Scenario& s, const std::string& mode, const Metrics& m,
                            double wall_time_s, const nlohmann::json& extra) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["mode"] = mode;
  j["duration_s"] = static_cast<double>(m.ticks) * s.period_s;
  j["period_s"] = s.period_s;
  j["ticks"] = m.ticks;
  j["position_error_rms_m"] = opt(m.position_error_rms_m);
  j["position_error_max_m"] = opt(m.position_error_max_m);
  j["master_motion_p2p_m"] = opt(m.master_motion_p2p_m);
  j["force_error_rms_N"] = opt(m.force_error_rms_N);
  j["peak_contact_force_N"] = opt(m.peak_contact_force_N);
  j["contact_fraction"] = opt(m.contact_fraction);
  j["rfob_error_rms_N"] = opt(m.rfob_error_rms_N);
  j["finite"] = m.finite;
  j["wall_time_s"] = wall_time_s;
  j["position_error_ratio"] = ratio(m.position_error_rms_m, m.master_motion_p2p_m);
  j["force_error_ratio"] = ratio(m.force_error_rms_N, m.peak_contact_force_N);
  j["rfob_error_ratio"] = ratio(m.rfob_error_rms_N, m.peak_contact_force_N);
  j["ticks_per_second"] = wall_time_s > 0.0 ? static_cast<double>(m.ticks) / wall_time_s : 0.0;
  j["scenario_hash"] = s.content_hash;
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  return j;
}

void write_json_atomic(const std::filesystem::path& path, const nlohmann::json& value) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot create " + tmp.string());
    out << value.dump(2) << '\n';
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + ": " + ec.message());
}

}  // namespace teleop::record
