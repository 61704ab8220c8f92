// teleop_plot: renders a run directory's trace.csv to a PNG (see
// teleop/launch/plot.hpp for the figure and the atomic-write contract).
// Exit status: 0 plot written, 1 plotting failed (one-line message on
// stderr), 2 bad command line, 130 interrupted (SIGINT/SIGTERM: gnuplot is
// stopped, no partial file is left).
#include <CLI/CLI.hpp>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "teleop/launch/cli.hpp"
#include "teleop/launch/plot.hpp"

namespace launch = teleop::launch;

int main(int argc, char** argv) {
  CLI::App app{
      "Plot a teleoperation run: positions, forces and function errors over time, from "
      "DIR/trace.csv (title from DIR/summary.json if present), written to DIR/plot.png."};
  app.name("teleop_plot");

  std::string dir;
  std::string out;
  bool keep_script = false;
  std::size_t max_points = 20000;
  launch::PlotOptions options;
  app.add_option("DIR", dir, "run directory containing trace.csv")->required();
  app.add_option("-o,--out", out, "output PNG (default: DIR/plot.png)");
  app.add_flag("--keep-script", keep_script,
               "keep what gnuplot was given next to the PNG: <out>.dat (the plotted samples) "
               "and <out>.gp (the figure's variables; `gnuplot <out>.gp` re-renders)");
  app.add_option("--max-points", max_points,
                 "at most this many points per series; longer traces are decimated")
      ->check(CLI::Range(std::size_t{2}, std::size_t{10'000'000}))
      ->capture_default_str();
  app.add_option("--from", options.from_s,
                 "plot the rows from this time on (s; default: the start of the run)")
      ->check(CLI::Number);
  app.add_option("--to", options.to_s, "plot the rows up to this time (s; default: its end)")
      ->check(CLI::Number);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help / the parse error
    return code == 0 ? launch::kExitOk : launch::kExitUsage;
  }

  if (!(options.from_s < options.to_s)) {
    std::cerr << "teleop_plot: --from must be before --to\n";
    return launch::kExitUsage;
  }
  options.out_png = out;
  options.keep_script = keep_script;
  options.max_points_per_series = max_points;
  options.stop = &launch::install_stop_signals();
  const std::filesystem::path png =
      out.empty() ? std::filesystem::path(dir) / "plot.png" : std::filesystem::path(out);
  try {
    launch::write_plot(dir, options);
  } catch (const std::exception& e) {
    std::cerr << "teleop_plot: " << e.what() << '\n';
    return launch::stop_requested() ? launch::kExitInterrupted : launch::kExitFailure;
  }
  std::cout << "wrote " << png.string() << '\n';
  return launch::kExitOk;
}
