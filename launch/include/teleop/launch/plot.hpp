// Run plot: renders a run directory's trace.csv (DESIGN.md §4) into one PNG
// with three stacked panels sharing the time axis, in the style of the
// thesis's bilateral figures 4-14 … 4-18:
//   1. positions [mm]: x_<id> of every manipulator, obstacle x_e (dashed),
//      operator intent x_h (thin grey);
//   2. forces [N]: f_op, −f_env, the RFOB estimates (thin dashed; bilateral:
//      fhat_m and −fhat_s, so action and reaction overlap under transparency),
//      contact ticks (the environment pushing, f_env ≠ 0) shaded;
//   2b. (planar mechanisms with an operator or a wall) task-space forces [N]:
//      per mechanism M, fop_x_M, fop_y_M and −fenv_x_M, −fenv_y_M (negated,
//      so under transparency the operator's force and the wall's reaction
//      overlap, as f_op and −f_env do), contact ticks shaded;
//   3. function errors: position-kind errors in mm on the left axis,
//      force-kind errors in N on the right axis (bilateral: ε_x− = eps_x,
//      ε_F+ = eps_f);
//   4. (bilateral runs with phases or a virtual object) the function space:
//      every eps_<function>, mm on the left, N on the right.
// A trace with a planar mechanism's tip (both tip_x_M and tip_y_M, m, in
// the plane's world frame) gets an x–y panel in a column right of the time
// panels (the canvas widened from 1400 to 2100 px; alone, without time
// panels, 1100 px): in mm at equal scale (a circle is round), each
// mechanism's tip path in a colour of its own (the same as its task-space
// forces), its reference path ref_x_M, ref_y_M dashed, the operator's hand
// target hand_x_M, hand_y_M thin grey. From summary.json's
//   "mechanisms": {"M": {"workspace_m": [xmin, xmax, ymin, ymax],
//                        "wall": {"point_m": [x, y], "normal": [nx, ny]}}}
// (wall null or absent: none) each workspace rectangle dotted, drawn once
// when mechanisms share it, and each wall's face (the line through point_m
// perpendicular to the normal, which points into free space) as a thick
// line clipped to the plotted range, the wall's side of it hatched. The
// range covers the paths and the workspaces.
// A run with phases has them shaded behind every panel and named on the
// first (their spans from summary.json's `phases`).
// The title comes from run_dir/summary.json when it exists (scenario, mode,
// position_error_rms_m, force_error_rms_N, peak_contact_force_N).
//
// The figure itself — styles, layout, axes, key — is the gnuplot script
// launch/plot/teleop_plot.gp, installed as share/teleop/teleop_plot.gp
// (find_plot_script()). This code computes only what the script cannot know:
// which panels and series this trace has, their data, titles, units and axes,
// and passes them to it as gnuplot variables (the script's header lists them).
//
// Column layout is detected from the trace header: with x_m and x_s present
// it is the bilateral layout; otherwise every x_<id> / fhat_<id> / eps_<name>
// column is plotted (x_h, x_e are never manipulators). The mechanisms'
// columns (tip_, ref_, hand_, fop_ or fenv_, then x_M or y_M; M matches
// [A-Za-z0-9_]+) are matched by those whole prefixes, so none is ever taken
// for a manipulator or a function. A path needs both its columns (tip_x_M
// without tip_y_M: no path of M), and the x–y panel a tip with a row whose
// x and y are both finite. An eps_<name> column is
// a force-kind error if summary.json lists {"functions": [{"name", "kind"}]}
// saying so, else if <name> contains "force"; otherwise position-kind.
// Unknown columns are ignored; "nan", "inf", empty or unparseable fields are
// gaps. A series with no finite sample is left out; x_h / f_op are left out
// when the trace shows no operator (x_h and f_op all zero or missing), x_e /
// −f_env when it shows no environment (x_e, f_env all zero and no contact).
//
// Long traces are decimated by a fixed stride ("every N-th row", plus the
// last row) so that at most max_points_per_series + 1 points are drawn per
// series. The decimated rows of the plotted series go to one data file (a
// temporary file beside the PNG), so gnuplot never re-reads the (possibly
// 100+ MB) trace once per series.
//
// Not real-time safe: reads files, spawns gnuplot (launch/spawn.hpp). Call
// after a run.
#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <stdexcept>

namespace teleop::launch {

// Any failure to produce the plot: gnuplot or its script not found, gnuplot
// failed (the message carries its stderr) or was interrupted, trace.csv
// missing / empty / without header / without data rows, output directory not
// writable. what() is one line.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlotOptions {
  // Where the PNG goes; empty: <run_dir>/plot.png.
  std::filesystem::path out_png;
  // Keep what gnuplot was given, also when it fails (to debug it):
  // <out_png with extension .dat>, the decimated series, and <… .gp>, the
  // variables followed by a `load` of the figure script. Re-running
  // `gnuplot plot.gp` reproduces the PNG.
  bool keep_script = false;
  // Decimation target: stride = ceil(rows / max_points_per_series). >= 2.
  std::size_t max_points_per_series = 20000;
  // The time window plotted: the rows with from_s <= t <= to_s (the whole
  // run by default). from_s < to_s; a window holding no row is a PlotError.
  double from_s = -std::numeric_limits<double>::infinity();
  double to_s = std::numeric_limits<double>::infinity();
  // gnuplot executable; empty: the first "gnuplot" on PATH.
  std::filesystem::path gnuplot;
  // The figure script; empty: find_plot_script().
  std::filesystem::path script;
  // gnuplot is killed and PlotError thrown after this long.
  double timeout_s = 120.0;
  // When given, gnuplot is killed and PlotError thrown as soon as *stop is
  // true while it runs (a tool's stop flag: Ctrl-C leaves no partial file).
  const std::atomic<bool>* stop = nullptr;
};

// Renders <run_dir>/trace.csv to the PNG named by options.out_png.
// Atomic: the PNG is rendered to a temporary file in the destination
// directory and renamed over the destination only when gnuplot succeeded and
// produced a PNG, so a failure never leaves a partial PNG nor replaces an
// existing one. Temporary files (PNG, data) are removed on every path.
// The PNG is written with mode 0644.
// Throws PlotError.
void write_plot(const std::filesystem::path& run_dir, const PlotOptions& options);

// Same, with default options; out_png empty: <run_dir>/plot.png.
void write_plot(const std::filesystem::path& run_dir, const std::filesystem::path& out_png = {});

// The figure script teleop_plot.gp: installed beside the executables
// (<directory of this executable>/../share/teleop/teleop_plot.gp, found via
// /proc/self/exe), else in the source tree this was built from
// (launch/plot/teleop_plot.gp). Throws PlotError naming both places when
// neither exists.
std::filesystem::path find_plot_script();
// The same search from `executable` (its installed layout) and then
// `source_script`; either may be empty (not looked at).
std::filesystem::path find_plot_script(const std::filesystem::path& executable,
                                       const std::filesystem::path& source_script);

}  // namespace teleop::launch
