#include "teleop/record/report.hpp"

#include <cstdio>
#include <string>

namespace teleop::record {
namespace {

std::string fmt(const nlohmann::json& v, double scale, const char* unit, int precision = 3) {
  if (!v.is_number()) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f %s", precision, v.get<double>() * scale, unit);
  return buf;
}

std::string pct(const nlohmann::json& v) {
  if (!v.is_number()) return "";
  char buf[48];
  std::snprintf(buf, sizeof buf, "  (%.3f %%)", 100.0 * v.get<double>());
  return buf;
}

}  // namespace

void print_summary(std::ostream& out, const nlohmann::json& s, const std::filesystem::path& dir,
                   const std::string& plot_name, const std::string& plot_error) {
  auto get = [&](const char* key) { return s.contains(key) ? s[key] : nlohmann::json(); };
  out << "scenario " << s.value("scenario", "?") << "  mode " << s.value("mode", "?") << "  "
      << get("ticks").dump() << " ticks, " << fmt(get("duration_s"), 1.0, "s", 2)
      << " simulated in " << fmt(get("wall_time_s"), 1.0, "s", 3) << " ("
      << fmt(get("ticks_per_second"), 1.0, "ticks/s", 0) << ")\n";
  out << "  position error rms   " << fmt(get("position_error_rms_m"), 1e3, "mm", 4)
      << pct(get("position_error_ratio")) << " of master motion "
      << fmt(get("master_motion_p2p_m"), 1e3, "mm", 1) << "\n";
  out << "  position error max   " << fmt(get("position_error_max_m"), 1e3, "mm", 4) << "\n";
  out << "  force error rms      " << fmt(get("force_error_rms_N"), 1.0, "N", 4)
      << pct(get("force_error_ratio")) << " of peak contact force "
      << fmt(get("peak_contact_force_N"), 1.0, "N", 3) << "\n";
  out << "  RFOB error rms       " << fmt(get("rfob_error_rms_N"), 1.0, "N", 4)
      << pct(get("rfob_error_ratio")) << "\n";
  out << "  contact fraction     " << fmt(get("contact_fraction"), 100.0, "%", 1) << "    finite "
      << (s.value("finite", false) ? "yes" : "NO") << "\n";
  if (s.contains("functions") && s["functions"].is_object()) {
    for (const auto& [name, f] : s["functions"].items()) {
      const std::string unit = f.value("unit", "");
      // Positions in mm or mrad, forces in N or N·m.
      const bool scaled = unit == "m" || unit == "rad";
      const char* shown = unit == "m" ? "mm" : unit == "rad" ? "mrad" : unit == "N·m" ? "N·m" : "N";
      out << "  function " << name << " (" << f.value("kind", "?") << ")  error rms "
          << fmt(f.value("error_rms", nlohmann::json()), scaled ? 1e3 : 1.0, shown, 4) << "  max "
          << fmt(f.value("error_max", nlohmann::json()), scaled ? 1e3 : 1.0, shown, 4) << "\n";
    }
  }
  if (s.contains("deadline_miss_fraction")) {
    out << "  deadline misses      " << fmt(get("deadline_miss_fraction"), 100.0, "%", 3)
        << "   latency p50/p99/max " << fmt(get("latency_p50_us"), 1.0, "", 1) << "/"
        << fmt(get("latency_p99_us"), 1.0, "", 1) << "/" << fmt(get("latency_max_us"), 1.0, "us", 1)
        << "\n";
  }
  out << "outputs: " << (dir / "trace.csv").string() << ", " << (dir / "summary.json").string()
      << "\n";
  if (!plot_name.empty() && plot_error.empty()) {
    out << "plot:    " << (dir / plot_name).string() << "\n";
  }
}

}  // namespace teleop::record
