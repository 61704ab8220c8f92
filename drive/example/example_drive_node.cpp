// example_drive_node: a slave node on the example serial drive — the model
// of a node main for a user's own drive (docs/deploy.md, "Plugging in a
// drive"). It registers the drive, then hands over to the stock node main:
//
//     example_drive_node S.yaml --drive example --drive-arg device=sim
//
// runs the scenario's slave on the simulated device (no hardware);
// --drive-arg device=/dev/ttyUSB0 on a real one. --manipulator ID picks
// another manipulator.
#include "register_example_drive.hpp"
#include "teleop/process/processes.hpp"

int main(int argc, char** argv) {
  teleop::drive::example::register_example_drive();
  return teleop::process::node_main(argc, argv, teleop::scenario::Role::slave);
}
