// A scenario file (DESIGN.md §4, schema v1) loaded into typed structs.
// Loading validates everything once; code downstream may trust the values.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/link.hpp"
#include "teleop/control/node_safety.hpp"
#include "teleop/control/params.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::scenario {

enum class Role { master, slave };

// A manipulator's coordinate: a slide (x in m, forces in N, masses in kg) or
// a revolute joint (x in rad, torques in N·m, inertias in kg·m²: the keys
// keep their SI names and are read in the joint's units, docs/control.md).
enum class Joint { prismatic, revolute };

// Where the disturbance observers are (thesis §5.6.2): one per manipulator
// in its node (robot space), or one per function on its virtual plant in the
// coordinator (function space; control::FunctionConfig::dob_cutoff_rad_s).
enum class ObserverSpace { robot, function };

// How the coordinator's ports of the link are kept passive
// (control/tdpa.hpp): not at all, or by the time-domain passivity approach.
enum class DelayCompensation { none, tdpa };

// One direction of the link, and a time during which the link's delay is
// another (both directions): the control library's own structs, under the
// keys' names (control/link.hpp).
using LinkDirectionSpec = control::LinkDirection;
using DelaySpikeSpec = control::DelaySpike;

// The network link between two sites (the `link:` key; control/link.hpp).
// `between` lists each site's processes: function_coordinator,
// plant_sim and <manipulator id>_node; by default the coordinator and the
// master-role nodes on the first, the other nodes and plant_sim on the
// second. The samples between the coordinator and a node on the other
// site cross it: the node's states (`states`) and the commands to it
// (`commands`); delay_s, jitter_s and loss given at the top apply to both
// unless a direction gives its own.
struct LinkSpec {
  LinkDirectionSpec states;    // to the coordinator
  LinkDirectionSpec commands;  // from the coordinator
  std::uint64_t seed = 1;
  std::array<std::vector<std::string>, 2> between;
  std::vector<DelaySpikeSpec> spikes;
  // The node corrects the coordinator's command for its own newer state
  // (scenario/link_ends.hpp); false: it applies the command as sent (the
  // comparison the delay study makes).
  bool own_state_correction = true;
  // remote[i]: manipulator i's node is not on the coordinator's site (set
  // by validation).
  std::vector<bool> remote;
};

// What simulates the manipulators: the built-in RK4 plant of independent
// 1-DOF axes, or a MuJoCo multibody model whose actuated joints they are.
enum class PlantEngine { rk4, mujoco };

// What acts on a mechanism's tip in task space (control/task_space.hpp).
// The operator's hand: F_op = C_h (p_h − p) + D_h (ṗ_h − ṗ).
struct TipOperatorSpec {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  control::Signal intent_x;  // x_h(t), m
  control::Signal intent_y;  // y_h(t), m
};

// A wall in the plane: its face is the line through (x_m, y_m) normal to
// (normal_x, normal_y), pointing from the wall into free space (unit length
// after loading).
struct TipWallSpec {
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double normal_x = 0.0;
  double normal_y = 0.0;
};

// The tip's working rectangle (the thesis's dexterous 20 × 20 mm square):
// with safety.limits the coordinator's tip workspace limit
// (control::TipWorkspace), and the plot draws it.
struct WorkspaceSpec {
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double y_min_m = 0.0;
  double y_max_m = 0.0;
};

// One mechanism of a mujoco plant: a pantograph model (MujocoPlant's
// contract, the thesis's geometry) whose motor joints are manipulators.
struct MechanismSpec {
  std::string name;
  std::string model;       // as written
  std::string model_path;  // resolved against the scenario file's directory
  std::optional<TipOperatorSpec> op;
  std::optional<TipWallSpec> wall;
  std::optional<WorkspaceSpec> workspace;
};

// What a mujoco plant's one model is: pantographs (MujocoPlant's contract,
// one or more mechanisms) or the three-legged platform
// (control::MujocoPlatformPlant's contract: its prismatic legs are the
// manipulators, the platform couples them).
enum class MechanismKind { pantograph, platform };

// What acts on the platform's centre (world frame): signals of t.
struct PlatformLoadSpec {
  control::Signal force_z_N;
  control::Signal torque_x_Nm;
  control::Signal torque_y_Nm;
};

struct PlantSpec {
  PlantEngine engine = PlantEngine::rk4;
  MechanismKind kind = MechanismKind::pantograph;
  std::optional<PlatformLoadSpec> platform_load;  // kind platform
  std::string model;                              // as written (mujoco, one mechanism)
  std::string model_path;                         // resolved against the scenario file's directory
  // mujoco: the mechanisms; `model` alone is one named after the file's stem.
  std::vector<MechanismSpec> mechanisms;
};

// A nonlinear term c·ζ(q) of a function (control::MapTerm) as the file
// gives it: the pantograph's tip coordinate over two manipulators' angles.
enum class MapType { pantograph_tip };

struct MapSpec {
  MapType type = MapType::pantograph_tip;
  control::TipAxis axis = control::TipAxis::x;
  std::vector<std::size_t> joints;  // manipulator indices: (θ1, θ5)
  double coefficient = 1.0;
  // Link lengths (m), kinematics.hpp's PantographGeometry.
  double a1_m = 0.040;
  double a2_m = 0.048;
  double a3_m = 0.048;
  double a4_m = 0.040;
  double a5_m = 0.030;
  double min_manipulability = 0.0;  // m²/rad²; below it the coordinator HOLDs
};

// Where a manipulator's own coordinate lies on the common world axis of a
// load (thesis §3.2.3): w = origin_m + direction · x. Two arms facing each
// other have opposite directions (mirrored mounts).
struct MountSpec {
  double origin_m = 0.0;
  double direction = 1.0;  // +1 or −1
};

struct ManipulatorSpec {
  std::string id;
  Role role = Role::master;
  control::ManipulatorParams plant;    // the true (simulated) parameters
  control::ManipulatorParams nominal;  // what the node believes
  double current_limit_A = 0.0;
  double initial_position_m = 0.0;
  double encoder_resolution_m = 0.0;    // 0: ideal encoder
  double brake_damping_Ns_per_m = 0.0;  // the drive's dynamic braking in SAFE; 0: coasts
  control::ObserverCutoffs observer;
  // This manipulator's workspace walls (default: safety.workspace_min/max_m).
  std::optional<double> workspace_min_m;
  std::optional<double> workspace_max_m;
  MountSpec mount;
  Joint joint = Joint::prismatic;
  std::string actuator;  // the MJCF actuator that drives it (mujoco plant)
  // How its node reaches the manipulator: `dds` (plant_sim over DDS),
  // `local` (the node simulates it in process), or a drive its node
  // executable registered (teleop/drive/drive.hpp).
  std::string drive = "dds";
  // The mechanism whose joint it is (mujoco plant): as written, and its
  // index into PlantSpec::mechanisms (the only one when not written).
  std::string mechanism_name;
  std::size_t mechanism = 0;
};

// A body on the world axis that the manipulators touch through one-sided
// spring-dampers (compression only), e.g. an object grasped between two arms.
struct LoadSpec {
  double mass_kg = 0.0;
  double width_m = 0.0;
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  double initial_position_m = 0.0;  // of its centre, on the world axis
};

// An external force by hand: force(t) while from_s <= t < to_s, on a
// manipulator (along its own x) or on the load (along the world axis).
struct HandSpec {
  std::optional<std::size_t> manipulator;  // index; nullopt: on the load
  control::Signal force;                   // N
  double from_s = 0.0;
  double to_s = std::numeric_limits<double>::infinity();
};

// The operator's hand: f_op = C_h (x_h − x) + D_h (ẋ_h − ẋ) on one manipulator.
struct OperatorSpec {
  std::size_t manipulator = 0;  // index into Scenario::manipulators
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  control::Signal intent;  // x_h(t), m
};

// Unilateral contact with a moving surface x_e(t) on one manipulator.
struct EnvironmentSpec {
  std::size_t manipulator = 0;
  double stiffness_N_per_m = 0.0;
  double damping_Ns_per_m = 0.0;
  control::Signal obstacle;  // x_e(t), m (a wall is a constant)
};

// Fail-safe behaviour (the `safety:` key; every field optional). The
// watchdog and the limits are on unless switched off explicitly.
//
// The node part (watchdog, HOLD, blending, workspace and velocity limits)
// is control::NodeSafetySettings under the keys' own names; the watchdog
// runs in realtime mode only (in lockstep simulated time waits for
// everyone), and the coordinator applies the same hold_after_s to the age
// of the newest node state. HOLD of a master is free motion
// (a = F̂_ext / M_n, no force feedback).
struct SafetySpec : control::NodeSafetySettings {
  // Re-engaging after HOLD, position functions start from their actual
  // value and return to their reference at this rate (m/s).
  double reengage_rate_m_per_s = 0.05;
  // In the coordinator, with the limits on, force functions see their
  // force error clamped to ±force_limit_N (+inf: no clamp).
  double force_limit_N = std::numeric_limits<double>::infinity();
  // Disengage on delay (with a link): when a sample the coordinator or a
  // remote node acts on is older than max_delay_s, the system HOLDs (the
  // slave holds, the master moves freely); it re-engages once the age has
  // stayed at or below max_delay_s for reengage_after_s. +inf: never.
  double max_delay_s = std::numeric_limits<double>::infinity();
  double reengage_after_s = 0.2;
};

// What starts a phase: a signal the coordinator sees crossing a value.
// signal is fhat_<manipulator id>, x_<manipulator id> or eps_<function>.
struct PhaseWhen {
  std::string signal;
  std::optional<double> above;  // exactly one of above / below
  std::optional<double> below;
};

// A set of functions in force together (thesis §3.2.4), in priority order
// (the rows of T). The first phase is in force from t = 0; each next one
// from at_s or from its `when`, after the one before it began.
struct PhaseSpec {
  std::string name;
  std::vector<std::string> functions;
  std::optional<double> at_s;
  std::optional<PhaseWhen> when;
  double ramp_s = 0.02;      // the accelerations are blended over this long
  bool keep_offset = false;  // indexing: see control::PhaseConfig
};

struct Scenario {
  std::string name;
  std::string source_path;  // file it was loaded from ("" when built in code)
  double duration_s = 0.0;
  double period_s = 0.0;
  // The nodes' inner loop (observers, safety, current) and the plant's step:
  // period_s / N for a whole N >= 1; nullopt: period_s (N = 1).
  std::optional<double> inner_period_s;
  int plant_substeps = 10;  // RK4 steps per inner period (mujoco: timesteps per period_s)
  double settle_s = 0.0;
  std::vector<ManipulatorSpec> manipulators;  // order = columns of T
  std::vector<control::FunctionConfig> functions;
  // function_maps[j]: function j's map terms (builders.hpp's function_configs
  // makes them FunctionConfig::maps). Empty, or one entry per function.
  std::vector<std::vector<MapSpec>> function_maps;
  PlantSpec plant;
  std::vector<PhaseSpec> phases;  // empty: the functions are T, as many as manipulators
  std::optional<OperatorSpec> op;
  std::optional<EnvironmentSpec> environment;
  std::optional<LoadSpec> load;
  std::vector<HandSpec> hands;
  SafetySpec safety;
  ObserverSpace observer_space = ObserverSpace::robot;
  std::optional<LinkSpec> link;
  DelayCompensation delay_compensation = DelayCompensation::none;
  // FNV-1a 64 of the file's bytes: peers compare it to refuse mismatched runs.
  std::uint64_t content_hash = 0;

  // Number of ticks of the run: round(duration_s / period_s).
  std::uint64_t ticks() const noexcept;
  // Inner steps per coordinator tick: N = round(period_s / inner_period_s),
  // 1 without inner_period_s (or where it rounds below 1: validation refuses it).
  int inner_steps() const noexcept;
  // The inner period as the loops use it: period_s / N (exactly period_s for N = 1).
  double inner_period() const noexcept;
  // What a phase's `when` signal names (fhat_<id>, x_<id>, eps_<function>),
  // as a trigger with its value and direction unset; nullopt when nothing.
  std::optional<control::PhaseTrigger> when_trigger(const std::string& signal) const noexcept;
  // Index of the function with this name, or nullopt.
  std::optional<std::size_t> find_function(const std::string& name) const noexcept;
  // Index of the phase with this name, or nullopt.
  std::optional<std::size_t> find_phase(const std::string& phase) const noexcept;
  // Index of the manipulator with this id, or nullopt.
  std::optional<std::size_t> find(const std::string& id) const noexcept;
};

// Bad scenario input. what() is one line:
//   "<file>:<line>: <key.path>: <what was expected>"   (line omitted if unknown)
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, std::string key_path, int line, const std::string& message);
  const std::string& file() const noexcept { return file_; }
  const std::string& key_path() const noexcept { return key_path_; }
  int line() const noexcept { return line_; }  // 1-based, 0 when unknown

 private:
  std::string file_;
  std::string key_path_;
  int line_;
};

// Reads and validates a scenario file. Throws ScenarioError on any problem.
Scenario load_scenario(const std::string& path);

// Parses scenario text (source_name is used in messages). Throws ScenarioError.
Scenario parse_scenario(const std::string& yaml_text, const std::string& source_name);

// Re-checks a scenario built or modified in code (same rules as loading).
// Throws ScenarioError with file "<scenario>".
void validate(const Scenario& scenario);

// The drives a node of this executable can run: `dds`, `local` and those
// registered (teleop::drive::register_drive), in that order.
std::vector<std::string> known_drives();

// Why a `local` drive cannot simulate manipulator i on its own (its plant
// couples it to another site: a shared load, one MuJoCo mechanism or
// platform); empty when it can.
std::string local_drive_refusal(const Scenario& scenario, std::size_t i);

// Sets manipulator i's drive (a command line's --drive): throws
// std::invalid_argument for a drive this executable does not know, or a
// `local` one local_drive_refusal refuses.
void set_drive(Scenario& scenario, std::size_t i, const std::string& name);

// A command line's --link SPEC: comma-separated KEY=VALUE of delay_s,
// jitter_s, loss (both directions), seed and own_state_correction
// (true/false), over the scenario's link (or a new one on the default
// sites), then validated as a file's link is. Throws std::invalid_argument
// naming the key for a SPEC it cannot read, ScenarioError (file
// "<scenario>", key path link.<key>) for a value out of range.
void set_link(Scenario& scenario, const std::string& spec);

// A command line's --link SPEC and --delay-compensation none|tdpa (each
// empty: not given) over the scenario's, as every executable that loads a
// scenario takes them: throws std::invalid_argument starting with the
// option's name. Either changes the content hash (the processes of a run
// must agree on what they run).
void apply_link_options(Scenario& scenario, const std::string& link_spec,
                        const std::string& delay_compensation);

// What the distributed processes (plant_sim, the nodes, the coordinator,
// the recorder, teleop_launch) cannot run: an inner period shorter than
// period_s with a manipulator on a dds drive (plant_sim steps once per
// period; a node with a local or registered drive runs the inner loop).
// Throws std::invalid_argument("inner_period_s: ...") for it; the one place
// that refusal is made. `only`: judge that manipulator's drive alone (a
// node, whose own drive is what it runs).
void check_distributed(const Scenario& scenario, std::optional<std::size_t> only = std::nullopt);

// A bilateral pair: exactly two prismatic manipulators, one master and one
// slave (their indices). The trace names their columns _m/_s and the coordinator
// reports ε_x and ε_F for them; any other set has no pair.
struct BilateralPair {
  std::size_t master = 0;
  std::size_t slave = 1;
};
std::optional<BilateralPair> bilateral_pair(const Scenario& scenario) noexcept;

}  // namespace teleop::scenario
