// function_coordinator: the function space — T, one controller per
// function, and the back-transform to the manipulators (DESIGN.md §2).
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  std::uint32_t instance = 0;
  bool standby = false;
  return teleop::process::process_main(
      argc, argv, "function_coordinator",
      "Computes the functions of the scenario from the nodes' states and sends each node its\n"
      "acceleration reference.",
      [&](CLI::App& app) {
        app.add_option("--instance", instance, "coordinator id (distinguishes coordinators)")
            ->check(CLI::Range(1u, 1000000u));
        app.add_flag("--standby", standby,
                     "hot standby (realtime): run alongside the primary with a lower ownership "
                     "strength; the nodes follow it when the primary falls silent");
      },
      [&](teleop::process::Context& ctx) {
        if (instance == 0) instance = standby ? 2 : 1;
        return teleop::process::run_coordinator(ctx, instance, standby);
      });
}
