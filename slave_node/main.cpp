// slave_node: the slave manipulator's node — velocity estimate, DOB, RFOB
// and acceleration control, between the driver (here: plant_sim over DDS)
// and the function coordinator.
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  return teleop::process::node_main(argc, argv, teleop::scenario::Role::slave);
}
