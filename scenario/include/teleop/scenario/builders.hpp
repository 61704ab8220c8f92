// Builds the control-library objects a scenario describes. Shared by the
// in-process simulator and by the distributed processes, so both run the
// same code with the same parameters.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "teleop/control/coordinator.hpp"
#include "teleop/control/mujoco_plant.hpp"
#include "teleop/control/mujoco_platform.hpp"
#include "teleop/control/node_controller.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario {

// The scenario's functions with their map terms built (FunctionConfig::maps
// from Scenario::function_maps): what the coordinator and the metrics use.
std::vector<control::FunctionConfig> function_configs(const Scenario& scenario);
control::PantographGeometry map_geometry(const MapSpec& map) noexcept;

// A node and its safety layer run at the inner period (Scenario::inner_period()).
control::NodeConfig node_config(const Scenario& scenario, std::size_t manipulator);
control::NodeSafetyConfig node_safety_config(const Scenario& scenario, std::size_t manipulator);
// The largest |a| the coordinator can send manipulator i: Σ_j |T⁻¹_ij| limit_j
// (+inf where a function set has maps: a = J(q)⁻¹ (v − J̇ q̇) has no bound).
double max_command_accel(const Scenario& scenario, std::size_t manipulator);
// The scenario's phases for the coordinator (names resolved to indices).
std::vector<control::PhaseConfig> phase_configs(const Scenario& scenario);
// The coordinator with the scenario's functions, phases and, with
// safety.limits, the force limit and the tips' workspace limits.
control::FunctionCoordinator make_coordinator(const Scenario& scenario);
// The workspace limit of each mechanism with a `workspace` (mechanism_models
// below), its wall the safety's wall_stiffness_per_s2 / wall_damping_per_s.
std::vector<control::TipWorkspace> tip_workspaces(const Scenario& scenario);

// One node's actuation step, shared by the in-process loop and the node
// process: the safety layer decides mode and acceleration (command age and
// HOLD request from the caller), the controller turns it into current.
struct NodeActuation {
  double current_A = 0.0;
  double accel_m_s2 = 0.0;
  control::NodeMode mode = control::NodeMode::active;
  std::uint32_t limits = 0;
};
NodeActuation actuate_node(control::NodeController& node, control::NodeSafety& safety, double t_s,
                           double command_age_s, bool hold_requested, double a_cmd,
                           std::uint32_t command_limits,
                           const control::NodeEstimate& estimate) noexcept;
// What a node holds between two coordinator ticks: the last command (its
// acceleration, HOLD request and limit flags).
struct HeldCommand {
  double accel_m_s2 = 0.0;
  bool hold_requested = false;
  std::uint32_t limits = 0;
};
// One inner step of a node (Scenario::inner_period_s, N > 1) after the
// coordinator's tick: observe the position measured one inner period after
// the last observation with the current the drive applied over it, then
// actuate_node with the held command, `command_age_s` old (m inner periods
// at inner step m). The node and its safety layer run at the inner period
// (node_config, node_safety_config). Shared by the in-process loop and,
// later, a node with its own drive loop.
NodeActuation inner_step(control::NodeController& node, control::NodeSafety& safety, double t_s,
                         double command_age_s, const HeldCommand& held, double measured_position,
                         double applied_current_A) noexcept;
// A MuJoCo plant's timesteps per inner period: plant_substeps / N (validation
// holds N to a divisor of plant_substeps).
int mujoco_substeps(const Scenario& scenario) noexcept;
// The plant for a subset of the manipulators (indices into the scenario),
// with the operator/environment models attached if their manipulator is in it.
// Every plant steps one inner period per advance(): the RK4 plant with
// plant_substeps steps, a MuJoCo plant with mujoco_substeps timesteps.
control::PlantConfig plant_config(const Scenario& scenario,
                                  const std::vector<std::size_t>& manipulators);
std::vector<std::size_t> all_manipulators(const Scenario& scenario);
// The scenario's hands on the manipulators of a subset, `on` renumbered to
// the subset's order (a hand on the load kept only when there is one; the
// MuJoCo plants refuse it, there is none there).
std::vector<control::HandForce> local_hands(const Scenario& scenario,
                                            const std::vector<std::size_t>& manipulators);
// The MuJoCo plant a scenario with plant.engine mujoco describes: manipulator
// i on the joint of its actuator, K_t as N·m/A, viscous friction as the
// joint's damping, Coulomb friction as its friction loss, the mass as its
// armature (kg·m²), brake damping as damping added while braking, the
// initial position as the motor angle (rad); each mechanism's operator and
// wall as its tip loads (the wall's normal scaled to unit length); `hand`
// on a manipulator as a torque on its joint.
control::MujocoJointPlantConfig mujoco_config(const Scenario& scenario);
// The same for the manipulators of a subset (indices into the scenario, in
// the plant's order): the mechanisms it drives, each whole (a mechanism it
// drives in part throws std::invalid_argument).
control::MujocoJointPlantConfig mujoco_config(const Scenario& scenario,
                                              const std::vector<std::size_t>& manipulators);
// The three-legged platform of a scenario with plant.kind platform: leg i
// manipulator i on its actuator's slide, its force constant, viscous friction
// as the slide's damping, Coulomb friction as its friction loss, the mass as
// the drive's mass reflected on the slide (armature), brake damping added
// while braking; plant.platform_load on the platform and `hand` on the legs.
// The platform couples its legs: a subset other than all of them throws
// std::invalid_argument.
control::MujocoPlatformConfig platform_config(const Scenario& scenario);
control::MujocoPlatformConfig platform_config(const Scenario& scenario,
                                              const std::vector<std::size_t>& manipulators);
// A platform scenario's small-angle map from the legs' extensions to the
// platform's (z, roll, pitch) at the assembly (MujocoPlatformPlant::
// pose_from_extensions, row-major); nullopt for any other plant. Throws
// what the plant's constructor throws.
std::optional<std::array<double, 9>> platform_pose_map(const Scenario& scenario);
// The mechanisms of a mujoco plant: plant.mechanisms, or for a scenario built
// in code with plant.model_path alone, one named after the file's stem.
std::vector<MechanismSpec> mechanisms_of(const Scenario& scenario);
// The one mechanism of `plant.model` alone, named after the file's stem.
MechanismSpec model_mechanism(const PlantSpec& plant);
control::TipLoads tip_loads(const MechanismSpec& mechanism);

// A mechanism as the recorder sees it: its kinematics and tip loads, and the
// manipulators that drive its motors, so that the tip and its forces follow
// from the joints' truth (control/task_space.hpp).
struct MechanismModel {
  std::string name;
  control::PantographGeometry geometry;
  control::TipLoads loads;
  std::optional<WorkspaceSpec> workspace;
  std::size_t theta1 = 0;  // manipulator indices
  std::size_t theta5 = 0;
};

// The mechanisms of a mujoco plant whose two motors are both manipulators
// (which drives which motor read from the models); empty for rk4 and a
// platform. Throws
// what MujocoJointPlant's constructor throws.
std::vector<MechanismModel> mechanism_models(const Scenario& scenario);
// The plant of a subset: the RK4 plant_config, or the MuJoCo plant of the
// mechanisms the subset drives, each whole (one site's pantograph; a subset
// that splits a mechanism throws std::invalid_argument). Throws what the
// plants' constructors throw.
std::unique_ptr<control::Plant> make_plant(const Scenario& scenario,
                                           const std::vector<std::size_t>& manipulators);

}  // namespace teleop::scenario
