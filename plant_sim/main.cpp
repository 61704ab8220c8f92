// plant_sim: simulates manipulators with their operator and environment,
// publishes encoder samples and applies the nodes' currents (DESIGN.md §3).
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  std::string manipulators;
  return teleop::process::process_main(
      argc, argv, "plant_sim",
      "Simulates the scenario's manipulators (all, or those given with --manipulators) with the\n"
      "operator and environment models; owns simulated time in lockstep mode.",
      [&](CLI::App& app) {
        app.add_option("--manipulators", manipulators,
                       "comma-separated manipulator ids to simulate (default: all), e.g. the "
                       "ones of one site");
      },
      [&](teleop::process::Context& ctx) {
        return teleop::process::run_plant(
            ctx, teleop::process::parse_manipulator_list(ctx.scenario, manipulators));
      });
}
