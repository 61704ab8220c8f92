// slave_node: the slave manipulator's node — velocity estimate, DOB, RFOB
// and acceleration control, between the driver (here: plant_sim over DDS)
// and the function coordinator.
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  std::string manipulator;
  return teleop::process::process_main(
      argc, argv, "slave_node",
      "Runs the local loop of the scenario's slave manipulator (or --manipulator ID).",
      [&](CLI::App& app) {
        app.add_option("--manipulator", manipulator,
                       "manipulator id to drive (default: the scenario's slave)");
      },
      [&](teleop::process::Context& ctx) {
        const std::size_t index = teleop::process::select_manipulator(
            ctx.scenario, manipulator, teleop::scenario::Role::slave);
        return teleop::process::run_node(ctx, index);
      });
}
