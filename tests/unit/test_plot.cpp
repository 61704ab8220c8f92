// Unit tests for teleop::launch::write_plot (launch/src/plot.cpp) and the
// figure script it runs (launch/plot/teleop_plot.gp).
// Each test writes a synthetic run directory under a fresh temp dir.
// Tests that render need gnuplot on PATH and are skipped without it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "shipped_scenarios.hpp"
#include "teleop/launch/plot.hpp"
#include "teleop/process/inprocess.hpp"
#include "teleop/record/metrics.hpp"
#include "teleop/record/trace.hpp"

namespace fs = std::filesystem;
using teleop::launch::find_plot_script;
using teleop::launch::PlotError;
using teleop::launch::PlotOptions;
using teleop::launch::write_plot;

namespace {

constexpr const char* kBilateralHeader =
    "t,x_m,v_m,x_s,v_s,x_h,x_e,f_op,f_env,fhat_m,fhat_s,i_m,i_s,eps_x,eps_f,contact";

bool have_gnuplot() {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / "gnuplot";
    if (::access(p.c_str(), X_OK) == 0) return true;
  }
  return false;
}

#define REQUIRE_GNUPLOT() \
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not on PATH"

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "teleop_test_plot.XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Bilateral trace: master tracks a 0.05 m, 1 rad/s sine; slave touches a
  // wall at 0.03 m (so contact, f_env < 0, happens near the crests).
  void write_bilateral_trace(int rows, double period_s = 0.01, const char* extra_header = "",
                             bool with_actors = true) const {
    std::ofstream out(dir_ / "trace.csv");
    out << kBilateralHeader << extra_header << "\n";
    for (int k = 0; k < rows; ++k) {
      const double t = k * period_s;
      const double x_h = 0.05 * std::sin(t);
      const double x_m = 0.048 * std::sin(t - 0.05);
      const double x_s = x_m - 0.0004 * std::sin(3.0 * t);
      const double x_e = 0.03;
      const bool contact = with_actors && x_s > x_e;
      const double f_env = contact ? -2000.0 * (x_s - x_e) : 0.0;
      const double f_op = with_actors ? 200.0 * (x_h - x_m) : 0.0;
      const double fhat_m = f_op + 0.05 * std::sin(40.0 * t);
      const double fhat_s = f_env + 0.05 * std::cos(30.0 * t);
      char line[512];
      if (with_actors) {
        std::snprintf(line, sizeof line,
                      "%.17g,%.17g,0.1,%.17g,0.1,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0.5,0.4,"
                      "%.17g,%.17g,%d",
                      t, x_m, x_s, x_h, x_e, f_op, f_env, fhat_m, fhat_s, x_m - x_s,
                      fhat_m + fhat_s, contact ? 1 : 0);
      } else {  // no operator / environment: those columns are nan or empty
        std::snprintf(line, sizeof line,
                      "%.17g,%.17g,0.1,%.17g,0.1,nan,,nan,0,%.17g,%.17g,0.5,0.4,%.17g,%.17g,0", t,
                      x_m, x_s, fhat_m, fhat_s, x_m - x_s, fhat_m + fhat_s);
      }
      out << line << extra_header << "\n";  // unknown columns, non-numeric contents
    }
  }

  // Two planar mechanisms (thesis ch. 5 pantographs), in m: the master's tip
  // on a 5 mm circle about (0, −69.172) mm with its reference and the
  // operator's hand (fop = 100 N/m × (hand − tip)), the slave's tip 4 mm
  // below it, held on a wall at y = −75 mm (fenv_y > 0, contact) while the
  // master goes lower. The master's tip x is nan at rows 300 … 309.
  void write_planar_trace(int rows) const {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_motor1,x_motor2,fhat_motor1,fhat_motor2,tip_x_master,tip_y_master,"
           "ref_x_master,ref_y_master,hand_x_master,hand_y_master,fop_x_master,fop_y_master,"
           "tip_x_slave,tip_y_slave,fenv_x_slave,fenv_y_slave,eps_tip_x,eps_tip_y,contact\n";
    for (int k = 0; k < rows; ++k) {
      const double t = 0.001 * k, w = 2.0 * std::numbers::pi;
      const double rx = 0.005 * std::cos(w * t), ry = -0.069172 + 0.005 * std::sin(w * t);
      const double mx = rx + 2e-5 * std::sin(9.0 * t), my = ry - 2e-5;
      const double hx = mx + 4e-4, hy = my - 3e-4;
      const double free_y = my - 0.004;  // where the slave would be without the wall
      const bool contact = free_y < -0.075;
      const double sy = contact ? -0.075 : free_y;
      const double fenv_y = contact ? 2000.0 * (-0.075 - free_y) : 0.0;
      const double tip_x = k >= 300 && k < 310 ? std::nan("") : mx;
      char line[640];
      std::snprintf(line, sizeof line,
                    "%.17g,1.07,1.07,0.001,-0.001,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                    "%.17g,%.17g,0,%.17g,%.17g,%.17g,%d",
                    t, tip_x, my, rx, ry, hx, hy, 100.0 * (hx - mx), 100.0 * (hy - my), mx, sy,
                    fenv_y, mx - rx, my - ry, contact ? 1 : 0);
      out << line << "\n";
    }
  }

  // Both mechanisms in one 20 × 20 mm workspace; the slave's wall at
  // y = −75 mm, free space above it; the master has none.
  void write_planar_summary() const {
    std::ofstream(dir_ / "summary.json") << R"({"scenario": "pantograph_teleop",
      "joints": {"motor1": "revolute", "motor2": "revolute"},
      "mechanisms": {
        "master": {"workspace_m": [-0.01, 0.01, -0.079172, -0.059172], "wall": null},
        "slave": {"workspace_m": [-0.01, 0.01, -0.079172, -0.059172],
                  "wall": {"point_m": [0.0, -0.075], "normal": [0.0, 1.0]}}}})";
  }

  std::set<std::string> entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
    return names;
  }

  fs::path dir_;
};

// PNG signature + IHDR width/height (big-endian at bytes 16..23).
struct PngInfo {
  bool valid = false;
  std::uint32_t width = 0, height = 0;
  std::uintmax_t size = 0;
};

PngInfo read_png(const fs::path& p) {
  PngInfo info;
  std::ifstream in(p, std::ios::binary);
  std::array<unsigned char, 24> b{};
  in.read(reinterpret_cast<char*>(b.data()), b.size());
  if (in.gcount() != 24) return info;
  constexpr std::array<unsigned char, 8> kMagic = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  info.valid = std::equal(kMagic.begin(), kMagic.end(), b.begin());
  const auto be32 = [&](std::size_t i) {
    return std::uint32_t{b[i]} << 24 | std::uint32_t{b[i + 1]} << 16 |
           std::uint32_t{b[i + 2]} << 8 | std::uint32_t{b[i + 3]};
  };
  info.width = be32(16);
  info.height = be32(20);
  info.size = fs::file_size(p);
  return info;
}

// The canvas is 1400 × 1100; 2100 wide with an x–y panel beside the time
// panels, 1100 with an x–y panel alone.
void expect_good_png(const fs::path& p, std::uint32_t width = 1400) {
  ASSERT_TRUE(fs::exists(p)) << p;
  const PngInfo png = read_png(p);
  EXPECT_TRUE(png.valid) << "bad PNG signature in " << p;
  EXPECT_EQ(png.width, width);
  EXPECT_EQ(png.height, 1100u);
  // Three panels of anti-aliased curves compress to well over 20 kB; a blank
  // or error image would be a few kB.
  EXPECT_GT(png.size, 20'000u);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Renders dir's trace keeping what gnuplot was given; returns the kept
// plot.gp (the figure's variables: keys, kinds, titles).
std::string render_keeping_script(const fs::path& dir, std::size_t max_points = 20000,
                                  std::uint32_t width = 1400) {
  PlotOptions opt;
  opt.keep_script = true;
  opt.max_points_per_series = max_points;
  write_plot(dir, opt);
  expect_good_png(dir / "plot.png", width);
  return read_text(dir / "plot.gp");
}

// The line of the kept script that sets `name` ("array name[…] = …" or
// "name = …"), empty when there is none.
std::string variable(const std::string& script, const std::string& name) {
  std::istringstream in(script);
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("array " + name + "[") || line.starts_with(name + " = ")) return line;
  }
  return {};
}

// The numbers of a kept "array name[n] = [a, b, …]".
std::vector<double> numbers(const std::string& script, const std::string& name) {
  std::string line = variable(script, name);
  const auto open = line.find("= [");
  if (open == std::string::npos) return {};
  std::replace(line.begin(), line.end(), ',', ' ');
  std::istringstream in(line.substr(open + 3, line.rfind(']') - open - 3));
  std::vector<double> out;
  for (double v = 0; in >> v;) out.push_back(v);
  return out;
}

// The names the kept script sets, in order (what gnuplot was given).
std::vector<std::string> variable_names(const std::string& script) {
  std::istringstream in(script);
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("#") || line.starts_with("if ") || line.starts_with("load ")) continue;
    if (line.starts_with("array ")) line = line.substr(6);
    names.push_back(line.substr(0, line.find_first_of("[ ")));
  }
  return names;
}

// The parts of `text` that are missing from it.
std::vector<std::string> missing(const std::string& text, const std::vector<std::string>& parts) {
  std::vector<std::string> out;
  for (const auto& p : parts) {
    if (text.find(p) == std::string::npos) out.push_back(p);
  }
  return out;
}

// What gnuplot is given for a trace without the mechanisms' columns, as
// before there was an x–y panel (outfile aside: the kept script sets it only
// when the command line does not).
const std::vector<std::string> kTimePanelVariables{
    "datafile",      "figure_title", "figure_note", "tmin",          "tmax",        "panel_ylabel",
    "panel_y2label", "series_panel", "series_kind", "series_colour", "series_axis", "series_key"};

template <class F>
std::string plot_error_message(F&& f) {
  try {
    f();
  } catch (const PlotError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected PlotError";
  return {};
}

// A stand-in for gnuplot: a shell script named gnuplot in a directory of its
// own, removed with the object.
class FakeGnuplot {
 public:
  explicit FakeGnuplot(const std::string& body) {
    std::string bin = (fs::temp_directory_path() / "teleop_fake_gnuplot.XXXXXX").string();
    if (::mkdtemp(bin.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    bin_ = bin;
    std::ofstream(bin_ / "gnuplot") << "#!/bin/sh\n" << body;
    fs::permissions(bin_ / "gnuplot", fs::perms::owner_all);
  }
  ~FakeGnuplot() { fs::remove_all(bin_); }
  FakeGnuplot(const FakeGnuplot&) = delete;
  FakeGnuplot& operator=(const FakeGnuplot&) = delete;
  fs::path path() const { return bin_ / "gnuplot"; }

 private:
  fs::path bin_;
};

}  // namespace

TEST_F(PlotTest, WritesValidPngForBilateralTraceAndNoStrayFiles) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(600);
  write_plot(dir_);
  expect_good_png(dir_ / "plot.png");
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "plot.png"}));
  // Readable by everyone like any other run output, not mkstemp's 0600.
  struct stat st {};
  ASSERT_EQ(::stat((dir_ / "plot.png").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
}

TEST_F(PlotTest, UsesSummaryForTheTitle) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(400);
  std::ofstream(dir_ / "summary.json")
      << R"({"scenario": "thesis_smc_sim1", "mode": "lockstep", "position_error_rms_m": 0.00012,
            "force_error_rms_N": 0.34, "peak_contact_force_N": 12.5, "finite": true})";
  const std::string script = render_keeping_script(dir_);
  EXPECT_EQ(missing(script, {"thesis_smc_sim1", "lockstep", "position error rms 0.12 mm",
                             "force error rms 0.34 N"}),
            std::vector<std::string>{});
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "summary.json", "plot.png", "plot.gp",
                                              "plot.dat"}));
}

TEST_F(PlotTest, PhasesAreShadedAndTheFunctionsGetAPanel) {
  REQUIRE_GNUPLOT();
  // switching.yaml run in process, its trace and summary as a run writes them.
  const teleop::scenario::Scenario s = teleop::test::load_shipped("switching");
  const teleop::record::TraceLayout layout = teleop::record::make_trace_layout(s);
  {
    teleop::record::TraceWriter trace(dir_ / "trace.csv", layout);
    teleop::record::MetricsAccumulator metrics(s, layout);
    teleop::process::run_inprocess(s, {}, [&](const teleop::record::TickRecord& r) {
      trace.write(r);
      metrics.add(r);
    });
    teleop::record::write_json_atomic(
        dir_ / "summary.json", teleop::record::make_summary(s, "inprocess", metrics.result(), 1.0));
  }
  const std::string script = render_keeping_script(dir_, 2000);
  EXPECT_EQ(missing(script, {"nphases = 3", "phase_start[3] = [0, 9, 12.4", "phase_name[3] = ",
                             "'bilateral'", "'heavy'", "'fixture'", "function value [mm]",
                             "function value [N]", "ε_{carry}", "ε_{force\\_sum}"}),
            std::vector<std::string>{});
}

TEST_F(PlotTest, MalformedSummaryIsIgnored) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(300);
  std::ofstream(dir_ / "summary.json") << "{ not json";
  write_plot(dir_);
  expect_good_png(dir_ / "plot.png");
}

TEST_F(PlotTest, WritesToExplicitOutputPath) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(300);
  write_plot(dir_, dir_ / "figure.png");
  expect_good_png(dir_ / "figure.png");
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "figure.png"}));
}

TEST_F(PlotTest, NoOperatorOrEnvironmentColumnsWithNanStillPlot) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(500, 0.01, "", /*with_actors=*/false);
  const std::string script = render_keeping_script(dir_);
  EXPECT_EQ(script.find("operator intent"), std::string::npos);
  EXPECT_EQ(script.find("obstacle"), std::string::npos);
  EXPECT_NE(script.find("f̂_m  RFOB"), std::string::npos);
}

TEST_F(PlotTest, IgnoresUnknownTrailingColumns) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(300, 0.01, ",latency_us,deadline_miss");
  write_plot(dir_);
  expect_good_png(dir_ / "plot.png");
}

TEST_F(PlotTest, GeneralLayoutForThreeManipulators) {
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_left,x_right,x_obj,v_left,v_right,v_obj,x_h,x_e,f_op,f_env,"
           "fhat_left,fhat_right,fhat_obj,i_left,i_right,i_obj,"
           "eps_grasp_center,eps_grasp_width,eps_squeeze_force,contact\n";
    for (int k = 0; k < 500; ++k) {
      const double t = 0.01 * k;
      out << t << ',' << 0.02 * std::sin(t) << ',' << 0.02 * std::sin(t) + 0.05 << ','
          << 0.02 * std::sin(t) + 0.025 << ",0,0,0,0,0,0,0," << std::cos(t) << ',' << -std::cos(t)
          << ",0,0,0,0," << 1e-4 * std::sin(5 * t) << ',' << 1e-4 << ',' << 0.2 * std::cos(7 * t)
          << ",0\n";
    }
  }
  const std::string script = render_keeping_script(dir_);
  // Force-kind by name ("force") on y2, position-kind on y1.
  EXPECT_EQ(missing(script, {"x_{obj}", "f̂_{right}", "ε_{squeeze\\_force}  [N, right]",
                             "ε_{grasp\\_width}  [mm, left]"}),
            std::vector<std::string>{});
}

TEST_F(PlotTest, RevoluteJointsArePlottedAsAnglesAndTorques) {
  // summary.json `joints`: every manipulator revolute (a mechanism's motors).
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_motor1,v_motor1,x_motor2,v_motor2,fhat_motor1,fhat_motor2,eps_tip_x,eps_tip_y\n";
    for (int k = 0; k < 200; ++k) {
      const double t = 0.01 * k;
      out << t << ',' << 1.07 + 0.1 * std::sin(t) << ",0," << 1.07 - 0.1 * std::sin(t) << ",0,"
          << 1e-3 << ',' << -1e-3 << ',' << 5e-3 * std::cos(t) << ',' << -0.069 << "\n";
    }
  }
  std::ofstream(dir_ / "summary.json")
      << R"({"functions": {"tip_x": {"kind": "position"}, "tip_y": {"kind": "position"}},
             "joints": {"motor1": "revolute", "motor2": "revolute"}})";
  const std::string script = render_keeping_script(dir_);
  EXPECT_EQ(missing(script, {"joint angle [rad]", "θ_{motor1}", "torque [N·m]",
                             "function value [mm]", "ε_{tip\\_x}  [mm, left]"}),
            std::vector<std::string>{});
  EXPECT_EQ(script.find("position [mm]"), std::string::npos);
  EXPECT_EQ(variable_names(script), kTimePanelVariables);  // eps_tip_x is no tip
}

// ---------------------------------------------------------------- planar mechanisms

TEST_F(PlotTest, XyPanelDrawsTipPathsWorkspaceAndWall) {
  REQUIRE_GNUPLOT();
  write_planar_trace(1000);
  write_planar_summary();
  const std::string script = render_keeping_script(dir_, 20000, /*width=*/2100);
  EXPECT_EQ(variable(script, "path_kind"),
            "array path_kind[4] = ['tip', 'reference', 'hand', 'tip']");
  EXPECT_EQ(variable(script, "path_colour"), "array path_colour[4] = [1, 1, 1, 2]");
  EXPECT_EQ(variable(script, "path_key"),
            "array path_key[4] = ['master  tip', 'master  reference', 'master  hand target', "
            "'slave  tip']");
  // One rectangle for the shared workspace; the range spans it (and the
  // paths inside it) plus 5 % of its 20 mm.
  EXPECT_EQ(variable(script, "workspace_rect"),
            "array workspace_rect[4] = [-10, 10, -79.172, -59.172]");
  EXPECT_EQ(variable(script, "workspace_key"),
            "array workspace_key[1] = ['workspace  master, slave']");
  EXPECT_EQ(variable(script, "xy_range"), "array xy_range[4] = [-11, 11, -80.172, -58.172]");
  // The slave's wall across the whole range, hatched on its side (below).
  EXPECT_EQ(variable(script, "wall_face"), "array wall_face[4] = [11, -75, -11, -75]");
  EXPECT_EQ(variable(script, "wall_key"), "array wall_key[1] = ['wall  slave']");
  const std::vector<double> hatch = numbers(script, "wall_hatch");
  ASSERT_EQ(hatch.size(), 8u);
  for (std::size_t i = 0; i < hatch.size(); i += 2) {
    EXPECT_LE(hatch[i + 1], -75.0) << "vertex " << i / 2;
    EXPECT_GE(hatch[i + 1], -80.172) << "vertex " << i / 2;
  }
  // The task-space forces: the operator's on the master, the wall's on the
  // slave (negated), each in its mechanism's colour, contact shaded.
  EXPECT_EQ(missing(variable(script, "series_key"),
                    {"'f_{op,x}  master', 'f_{op,y}  master', '−f_{env,x}  slave', "
                     "'−f_{env,y}  slave', 'contact'"}),
            std::vector<std::string>{});
  EXPECT_NE(variable(script, "panel_ylabel").find("'task-space force [N]'"), std::string::npos);
  EXPECT_NE(variable(script, "series_kind")
                .find("'task_operator_x', 'task_operator_y', 'task_environment_x', "
                      "'task_environment_y', 'contact'"),
            std::string::npos);
}

// The data file holds the tips, references and hands in mm after the
// series (the script's columns nseries + 2k, nseries + 2k + 1), gaps as NaN.
TEST_F(PlotTest, XyPathsAreInTheDataFileInMm) {
  REQUIRE_GNUPLOT();
  write_planar_trace(1000);
  const std::string script = render_keeping_script(dir_, 20000, /*width=*/2100);
  const std::size_t nseries = numbers(script, "series_axis").size();
  const std::string data = read_text(dir_ / "plot.dat");
  EXPECT_NE(data.find(", tip_x_master [mm], tip_y_master [mm], ref_x_master [mm], "
                      "ref_y_master [mm], hand_x_master [mm], hand_y_master [mm], "
                      "tip_x_slave [mm], tip_y_slave [mm]\n"),
            std::string::npos);
  std::istringstream lines(data);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("#")) continue;
    std::istringstream fields(line);
    rows.emplace_back();
    for (std::string f; fields >> f;) rows.back().push_back(f);
  }
  ASSERT_EQ(rows.size(), 1000u);
  ASSERT_EQ(rows[0].size(), 1 + nseries + 8);
  // t = 0: the master's tip at (5, −69.192) mm, the slave's 4 mm below.
  const auto at = [&](std::size_t row, std::size_t k) { return std::stod(rows[row][k]); };
  EXPECT_DOUBLE_EQ(at(0, 1 + nseries), 5.0);
  EXPECT_NEAR(at(0, 2 + nseries), -69.192, 1e-9);
  EXPECT_NEAR(at(0, 7 + nseries), 5.0, 1e-9);
  EXPECT_NEAR(at(0, 8 + nseries), -73.192, 1e-9);
  EXPECT_EQ(rows[305][1 + nseries], "NaN");  // the gap
  EXPECT_NE(rows[305][2 + nseries], "NaN");
}

TEST_F(PlotTest, TraceWithoutTipColumnsHasTheTimePanelsOnly) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(300);
  const std::string script = render_keeping_script(dir_);  // 1400 wide
  EXPECT_EQ(variable_names(script), kTimePanelVariables);
  // Exactly today's panels and series.
  EXPECT_EQ(variable(script, "panel_ylabel"),
            "array panel_ylabel[3] = ['position [mm]', 'force [N]', 'ε_x^−  [mm]']");
  EXPECT_EQ(variable(script, "series_kind"),
            "array series_kind[11] = ['master', 'slave', 'obstacle', 'intent', 'operator', "
            "'environment', 'rfob_master', 'rfob_slave', 'contact', 'eps_x', 'eps_f']");
  EXPECT_EQ(variable(script, "series_panel"),
            "array series_panel[11] = [1, 1, 1, 1, 2, 2, 2, 2, 2, 3, 3]");
}

// fop_x_master and the other mechanisms' columns are matched by their own
// prefixes: none is a manipulator (x_<id>), an RFOB (fhat_<id>) or a
// function (eps_<name>); a name outside [A-Za-z0-9_]+ is ignored.
TEST_F(PlotTest, MechanismColumnsAreNeitherManipulatorsNorFunctions) {
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_left,fop_x_master,fop_y_master,fhat_left,fenv_x_master,eps_grasp,tip_x_master,"
           "hand_x_master,hand_y_master,ref_y_master,tip_q_master,fop_x_bad-name,ref_x_eps\n";
    for (int k = 0; k < 200; ++k) {
      const double t = 0.01 * k;
      out << t << ',' << 0.01 * std::sin(t) << ",0.5,-0.5,0.1,0.2,1e-4," << 0.01 * t
          << ",0.1,0.2,0.3,0.4,0.5,0.6\n";
    }
  }
  const std::string script = render_keeping_script(dir_);
  EXPECT_EQ(variable(script, "series_key"),
            "array series_key[6] = ['x_{left}', 'f̂_{left}  RFOB', 'f_{op,x}  master', "
            "'f_{op,y}  master', '−f_{env,x}  master', 'ε_{grasp}  [mm, left]']");
  EXPECT_EQ(variable(script, "panel_ylabel"),
            "array panel_ylabel[4] = ['position [mm]', 'force [N]', 'task-space force [N]', "
            "'function value [mm]']");
  EXPECT_EQ(variable_names(script), kTimePanelVariables);  // no tip pair: no x–y panel
}

TEST_F(PlotTest, TipXWithoutTipYGivesNoXyPanel) {
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_a,tip_x_a,ref_x_a,ref_y_a,tip_y_b\n";
    for (int k = 0; k < 100; ++k) out << 0.01 * k << ",0.01,0.02,0.03,0.04,0.05\n";
  }
  const std::string script = render_keeping_script(dir_);  // 1400 wide: no column for it
  EXPECT_EQ(variable_names(script), kTimePanelVariables);
  EXPECT_EQ(read_text(dir_ / "plot.dat").find("tip_"), std::string::npos);
}

// Only tip columns, no summary.json: the x–y panel alone (no time panel to
// draw), decimated like any series, its gap kept.
TEST_F(PlotTest, XyPanelAloneIsDecimatedAndKeepsItsGaps) {
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,tip_x_pantograph,tip_y_pantograph\n";
    for (int k = 0; k < 2000; ++k) {
      const double a = 2.0 * std::numbers::pi * k / 2000.0;
      out << 0.001 * k << ',' << (k >= 500 && k < 600 ? "nan" : std::to_string(0.005 * std::cos(a)))
          << ',' << -0.069 + 0.005 * std::sin(a) << "\n";
    }
  }
  const std::string script = render_keeping_script(dir_, 100, /*width=*/1100);
  EXPECT_EQ(variable(script, "path_key"), "array path_key[1] = ['pantograph  tip']");
  EXPECT_EQ(variable(script, "panel_ylabel"), "");
  EXPECT_EQ(variable(script, "workspace_rect"), "");
  EXPECT_EQ(variable(script, "wall_face"), "");
  std::istringstream data(read_text(dir_ / "plot.dat"));
  std::size_t rows = 0, gaps = 0;
  for (std::string line; std::getline(data, line);) {
    if (line.starts_with("#")) continue;
    ++rows;
    if (line.find("NaN") != std::string::npos) ++gaps;
  }
  EXPECT_LE(rows, 101u);  // every 20th row and the last
  EXPECT_EQ(gaps, 5u);    // rows 500, 520, …, 580
}

// A slanted wall: its face is cut at the range's border, its hatched side
// lies inside the range behind the face; a wall that misses the range and a
// malformed workspace are left out.
TEST_F(PlotTest, SlantedWallIsClippedToTheRange) {
  REQUIRE_GNUPLOT();
  {
    std::ofstream out(dir_ / "trace.csv");
    out << "t,x_a,tip_x_arm,tip_y_arm,tip_x_leg,tip_y_leg\n";
    for (int k = 0; k < 400; ++k) {
      const double a = 2.0 * std::numbers::pi * k / 400.0;
      out << 0.01 * k << ",0," << 0.03 * std::cos(a) << ',' << 0.01 * std::sin(a) << ",0,0\n";
    }
  }
  std::ofstream(dir_ / "summary.json") << R"({"mechanisms": {
      "arm": {"workspace_m": [-0.04, 0.04, -0.02, 0.02],
              "wall": {"point_m": [0.01, 0.01], "normal": [-0.6, -0.8]}},
      "leg": {"workspace_m": [0.01, -0.01, 0, 1],
              "wall": {"point_m": [5.0, 5.0], "normal": [0, 1]}}}})";
  const std::string script = render_keeping_script(dir_, 20000, /*width=*/2100);
  EXPECT_EQ(variable(script, "workspace_key"), "array workspace_key[1] = ['workspace  arm']");
  EXPECT_EQ(variable(script, "wall_key"), "array wall_key[1] = ['wall  arm']");
  const std::vector<double> r = numbers(script, "xy_range");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r, (std::vector<double>{-44, 44, -24, 24}));
  const auto inside = [&](double x, double y) {
    return x >= r[0] - 1e-6 && x <= r[1] + 1e-6 && y >= r[2] - 1e-6 && y <= r[3] + 1e-6;
  };
  const auto on_border = [&](double x, double y) {
    return std::min({std::abs(x - r[0]), std::abs(x - r[1]), std::abs(y - r[2]),
                     std::abs(y - r[3])}) < 1e-6;
  };
  // n · (q − p) in mm: 0 on the face, < 0 on the wall's side.
  const auto side = [](double x, double y) { return -0.6 * (x - 10.0) - 0.8 * (y - 10.0); };
  const std::vector<double> face = numbers(script, "wall_face");
  ASSERT_EQ(face.size(), 4u);
  for (std::size_t i = 0; i < 4; i += 2) {
    EXPECT_TRUE(inside(face[i], face[i + 1]) && on_border(face[i], face[i + 1]))
        << face[i] << ", " << face[i + 1];
    EXPECT_NEAR(side(face[i], face[i + 1]), 0.0, 1e-6);
  }
  const std::vector<double> hatch = numbers(script, "wall_hatch");
  ASSERT_GE(hatch.size(), 6u);
  EXPECT_EQ(numbers(script, "wall_hatch_end"), std::vector<double>{double(hatch.size() / 2)});
  for (std::size_t i = 0; i < hatch.size(); i += 2) {
    EXPECT_TRUE(inside(hatch[i], hatch[i + 1])) << hatch[i] << ", " << hatch[i + 1];
    EXPECT_LE(side(hatch[i], hatch[i + 1]), 1e-6) << hatch[i] << ", " << hatch[i + 1];
  }
}

TEST_F(PlotTest, LongTraceIsDecimatedToAtMostMaxPointsPerSeries) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(50'000, 0.001);
  (void)render_keeping_script(dir_, 1000);
  std::istringstream data(read_text(dir_ / "plot.dat"));
  std::string block = "\n";
  for (std::string line; std::getline(data, line);) {
    if (!line.starts_with("#")) block += line + "\n";
  }
  const auto rows = std::count(block.begin(), block.end(), '\n') - 1;
  EXPECT_GE(rows, 900);
  EXPECT_LE(rows, 1001);  // every 50th row plus the last
  EXPECT_NE(block.find("\n49.999 "), std::string::npos) << "last row must be kept";
}

TEST_F(PlotTest, ATimeWindowPlotsOnlyItsRows) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(1000, 0.01);  // t = 0 … 9.99 s
  PlotOptions opt;
  opt.keep_script = true;
  opt.from_s = 2.0;
  opt.to_s = 4.0;
  write_plot(dir_, opt);
  std::istringstream data(read_text(dir_ / "plot.dat"));
  double first = 1e9, last = -1e9;
  long rows = 0;
  for (std::string line; std::getline(data, line);) {
    if (line.empty() || line.starts_with("#")) continue;
    const double t = std::stod(line.substr(0, line.find(' ')));
    first = std::min(first, t);
    last = std::max(last, t);
    ++rows;
  }
  EXPECT_EQ(rows, 201);  // t = 2.00 … 4.00, all plotted
  EXPECT_DOUBLE_EQ(first, 2.0);
  EXPECT_DOUBLE_EQ(last, 4.0);
  EXPECT_NE(read_text(dir_ / "plot.gp").find("201 rows from 2 s to 4 s, all plotted"),
            std::string::npos);
  opt.from_s = 20.0;
  opt.to_s = std::numeric_limits<double>::infinity();
  EXPECT_NE(plot_error_message([&] { write_plot(dir_, opt); }).find("no row from 20 s to the end"),
            std::string::npos);
  opt.from_s = 4.0;
  opt.to_s = 2.0;
  EXPECT_NE(plot_error_message([&] { write_plot(dir_, opt); }).find("from < to"),
            std::string::npos);
}

TEST_F(PlotTest, MissingTraceThrowsAndCreatesNothing) {
  const std::string msg = plot_error_message([&] { write_plot(dir_); });
  EXPECT_NE(msg.find("trace.csv"), std::string::npos) << msg;
  EXPECT_TRUE(entries().empty());
}

TEST_F(PlotTest, MissingRunDirectoryThrows) {
  EXPECT_THROW(write_plot(dir_ / "no_such_run"), PlotError);
}

TEST_F(PlotTest, EmptyTraceThrows) {
  std::ofstream(dir_ / "trace.csv").close();
  const std::string msg = plot_error_message([&] { write_plot(dir_); });
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
}

TEST_F(PlotTest, HeaderOnlyTraceThrowsAndLeavesNoTempFiles) {
  std::ofstream(dir_ / "trace.csv") << kBilateralHeader << "\n";
  const std::string msg = plot_error_message([&] { write_plot(dir_); });
  EXPECT_NE(msg.find("no data rows"), std::string::npos) << msg;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
}

TEST_F(PlotTest, TraceWithoutHeaderThrows) {
  std::ofstream(dir_ / "trace.csv") << "0,0.1,0,0.1\n0.01,0.2,0,0.2\n";
  const std::string msg = plot_error_message([&] { write_plot(dir_); });
  EXPECT_NE(msg.find("no header"), std::string::npos) << msg;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
}

TEST_F(PlotTest, MissingGnuplotThrowsClearError) {
  write_bilateral_trace(100);
  const char* old = std::getenv("PATH");
  const std::string saved = old != nullptr ? old : "";
  ::setenv("PATH", (dir_ / "empty_bin").c_str(), 1);
  const std::string msg = plot_error_message([&] { write_plot(dir_); });
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(msg.find("gnuplot not found"), std::string::npos) << msg;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
}

// A failing gnuplot must not replace an existing plot.png, must report its
// stderr, and must leave no temporary PNG or data file behind.
TEST_F(PlotTest, FailingGnuplotKeepsOldPngAndReportsStderr) {
  write_bilateral_trace(100);
  std::ofstream(dir_ / "plot.png") << "old plot";
  const FakeGnuplot fake("echo 'line 7: undefined variable: boom' >&2\nexit 1\n");
  PlotOptions opt;
  opt.gnuplot = fake.path();
  const std::string msg = plot_error_message([&] { write_plot(dir_, opt); });

  EXPECT_NE(msg.find("gnuplot failed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("undefined variable: boom"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "message must be one line: " << msg;
  EXPECT_EQ(read_text(dir_ / "plot.png"), "old plot");
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "plot.png"}));
}

TEST_F(PlotTest, ReplacesExistingPngOnSuccess) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(200);
  std::ofstream(dir_ / "plot.png") << "old plot";
  write_plot(dir_);
  expect_good_png(dir_ / "plot.png");
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "plot.png"}));
}

// A gnuplot that never ends is killed after the timeout, or at once when the
// caller's stop flag is set (Ctrl-C in teleop_plot); no file is left.
TEST_F(PlotTest, HungGnuplotIsKilledAfterTimeoutOrOnStop) {
  write_bilateral_trace(100);
  const FakeGnuplot fake("exec sleep 30\n");
  for (const bool stop : {false, true}) {
    SCOPED_TRACE(stop ? "stop flag" : "timeout");
    const std::atomic<bool> flag{true};
    PlotOptions opt;
    opt.gnuplot = fake.path();
    opt.timeout_s = stop ? 60.0 : 0.3;
    if (stop) opt.stop = &flag;
    const auto start = std::chrono::steady_clock::now();
    const std::string msg = plot_error_message([&] { write_plot(dir_, opt); });
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_NE(msg.find(stop ? "interrupted" : "did not finish"), std::string::npos) << msg;
    EXPECT_LT(elapsed_s, 5.0);
    EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
  }
}

TEST_F(PlotTest, KeepScriptKeepsScriptAlsoWhenGnuplotFails) {
  write_bilateral_trace(100);
  const FakeGnuplot fake("echo 'no terminal' >&2\nexit 1\n");
  PlotOptions opt;
  opt.gnuplot = fake.path();
  opt.keep_script = true;
  const std::string msg = plot_error_message([&] { write_plot(dir_, opt); });

  EXPECT_NE(msg.find("script kept"), std::string::npos) << msg;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv", "plot.gp", "plot.dat"}));
}

// The kept plot.gp names the figure script and re-renders the same PNG.
TEST_F(PlotTest, KeptScriptReRendersThePlot) {
  REQUIRE_GNUPLOT();
  write_bilateral_trace(300);
  PlotOptions opt;
  opt.keep_script = true;
  write_plot(dir_, opt);
  const std::string kept = read_text(dir_ / "plot.gp");
  EXPECT_NE(kept.find("load '" + find_plot_script().string() + "'"), std::string::npos) << kept;
  const fs::path again = dir_ / "again.png";
  const std::string command =
      "cd '" + dir_.string() + "' && gnuplot -e \"outfile='" + again.string() + "'\" plot.gp";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  EXPECT_EQ(read_text(again), read_text(dir_ / "plot.png"));
}

// ---------------------------------------------------------------- the figure script

TEST(PlotScript, IsFoundInTheSourceTreeFromABuildTreeBinary) {
  const fs::path script = find_plot_script();
  EXPECT_EQ(script, fs::path(TELEOP_SOURCE_DIR) / "launch" / "plot" / "teleop_plot.gp");
  EXPECT_TRUE(fs::is_regular_file(script));
}

TEST_F(PlotTest, InstalledScriptBesideTheExecutableComesFirst) {
  fs::create_directories(dir_ / "bin");
  fs::create_directories(dir_ / "share" / "teleop");
  std::ofstream(dir_ / "share" / "teleop" / "teleop_plot.gp") << "# installed\n";
  EXPECT_EQ(find_plot_script(dir_ / "bin" / "teleop_sim", find_plot_script()),
            dir_ / "share" / "teleop" / "teleop_plot.gp");
}

TEST_F(PlotTest, MissingScriptGivesAClearError) {
  const fs::path exe = dir_ / "bin" / "teleop_sim";
  const fs::path source = dir_ / "src" / "launch" / "plot" / "teleop_plot.gp";
  const std::string msg = plot_error_message([&] { (void)find_plot_script(exe, source); });
  EXPECT_NE(msg.find("teleop_plot.gp was not found"), std::string::npos) << msg;
  EXPECT_NE(msg.find((dir_ / "share" / "teleop" / "teleop_plot.gp").string()), std::string::npos)
      << msg;
  EXPECT_NE(msg.find(source.string()), std::string::npos) << msg;

  write_bilateral_trace(100);
  PlotOptions opt;
  opt.script = dir_ / "no_such_script.gp";
  const std::string run = plot_error_message([&] { write_plot(dir_, opt); });
  EXPECT_NE(run.find("no_such_script.gp does not exist"), std::string::npos) << run;
  EXPECT_EQ(entries(), (std::set<std::string>{"trace.csv"}));
}

// Run by hand without its variables, the script says which one is missing.
TEST_F(PlotTest, ScriptWithoutItsVariablesNamesTheMissingOne) {
  REQUIRE_GNUPLOT();
  const std::string command = "gnuplot -e \"outfile='" + (dir_ / "x.png").string() + "'\" '" +
                              find_plot_script().string() + "' 2> '" + (dir_ / "err.txt").string() +
                              "'";
  EXPECT_NE(std::system(command.c_str()), 0);
  const std::string err = read_text(dir_ / "err.txt");
  EXPECT_NE(err.find("datafile is not set"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "x.png"));
}
