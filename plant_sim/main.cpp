// plant_sim: simulates manipulators with their operator and environment,
// publishes encoder samples and applies the nodes' currents (DESIGN.md §3).
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  std::string manipulators;
  teleop::process::PlantClock clock;
  double start_offset_s = -1.0;
  return teleop::process::process_main(
      argc, argv, "plant_sim",
      "Simulates the scenario's manipulators (all, or those given with --manipulators) with the\n"
      "operator and environment models; owns simulated time in lockstep mode.",
      [&](CLI::App& app) {
        app.add_option("--manipulators", manipulators,
                       "comma-separated manipulator ids to simulate (default: all), e.g. the "
                       "ones of one site");
        app.add_option("--start-offset-s", start_offset_s,
                       "TEST HOOK (realtime): release tick 0 this many seconds after a whole "
                       "multiple of the period on CLOCK_MONOTONIC, so that two plant_sims on one "
                       "machine tick with a chosen phase between them")
            ->check(CLI::Range(0.0, 10.0));
        app.add_option("--clock-skew-ppm", clock.skew_ppm,
                       "TEST HOOK (realtime): run the tick clock this many ppm slow (negative: "
                       "fast), as a different crystal would")
            ->check(CLI::Range(-10000.0, 10000.0));
      },
      [&](teleop::process::Context& ctx) {
        if (start_offset_s >= 0.0) clock.start_offset_s = start_offset_s;
        if (ctx.options.mode != teleop::process::Mode::realtime &&
            (clock.start_offset_s || clock.skew_ppm != 0.0)) {
          throw std::invalid_argument(
              "--start-offset-s and --clock-skew-ppm act on the realtime clock: use --mode realtime");
        }
        return teleop::process::run_plant(
            ctx, teleop::process::parse_manipulator_list(ctx.scenario, manipulators), clock);
      });
}
