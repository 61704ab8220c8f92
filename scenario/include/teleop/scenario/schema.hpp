// The scenario schema (DESIGN.md §4, docs/scenarios.md) as data: one table
// per section of a scenario file. A row names a key as the file spells it,
// the struct field it fills, whether it is required, the rule its value must
// keep, its unit and its meaning in one line. The loader takes from the
// tables the keys a map allows, how each value is read, the checks and their
// messages; a key left out keeps the struct's own default. docs/scenarios.md
// shows the tables, and a unit test keeps the two equal.
//
// What a table cannot say stays code in the loader: rules between keys
// (T's rank, unique ids, safe_after_s > hold_after_s, a whole number of
// ticks, initial positions inside the workspace) and the nested maps and
// lists (rows of type Nested).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario::schema {

enum class Need : std::uint8_t { optional, required };

// The rule a value keeps. Checked after parsing and by validate(), so code
// that builds a scenario meets the same rules as a file.
enum class Rule : std::uint8_t {
  any,                   // none of its own
  finite,                // a finite number
  positive,              // a finite number > 0
  nonnegative,           // a finite number >= 0
  fraction,              // a number > 0 and <= 1
  positive_or_infinite,  // a number > 0; +inf means none
  at_least_one,          // an integer >= 1
  nonempty,              // a non-empty text
  identifier,            // [A-Za-z0-9_]+
};

// A key the section's code reads itself: a list, a map, a signal or one of
// a set of words. `type` is what the docs call its value.
struct Nested {
  std::string_view type;
};

// A text the loader reads and ignores (a note for the reader of the file).
struct Ignored {};

template <typename T>
using Member = std::variant<Nested, Ignored, double T::*, std::optional<double> T::*, int T::*,
                            bool T::*, std::string T::*>;

template <typename T>
struct Field {
  std::string_view key;
  Member<T> member;
  Need need = Need::optional;
  Rule rule = Rule::any;
  std::string_view unit;  // SI; "" for a pure number or a non-number
  std::string_view doc;
};

// ---------------------------------------------------------------- top level

inline constexpr Field<Scenario> kTopFields[] = {
    {"name", &Scenario::name, Need::required, Rule::nonempty, "", "names the run in summary.json"},
    {"duration_s", &Scenario::duration_s, Need::required, Rule::positive, "s",
     "length of the run, a whole number of periods"},
    {"period_s", &Scenario::period_s, Need::required, Rule::positive, "s", "control period Ts"},
    {"inner_period_s", &Scenario::inner_period_s, Need::optional, Rule::positive, "s",
     "the nodes' inner loop (observers, safety, current) and the plant's step, period_s / N for "
     "a whole N (1 to 1000); default period_s; distributed only on local (or registered) drives *(added)*"},
    {"plant_substeps", &Scenario::plant_substeps, Need::optional, Rule::at_least_one, "",
     "RK4 steps of the plant per inner period (per period without inner_period_s); mujoco: "
     "model timesteps per period"},
    {"settle_s", &Scenario::settle_s, Need::optional, Rule::nonnegative, "s",
     "metrics ignore t < settle_s; less than duration_s"},
    {"manipulators", Nested{"list of maps"}, Need::required, Rule::any, "",
     "1 to 8; their order is the column order of T"},
    {"functions", Nested{"list of maps"}, Need::required, Rule::any, "",
     "the rows of T, as many as manipulators; with `phases`, up to 8 to choose from"},
    {"phases", Nested{"list of maps"}, Need::optional, Rule::any, "",
     "function sets switched while running; none: the functions are T throughout"},
    {"operator", Nested{"map"}, Need::optional, Rule::any, "",
     "the operator's hand on one manipulator"},
    {"environment", Nested{"map"}, Need::optional, Rule::any, "",
     "contact with a moving surface on one manipulator"},
    {"load", Nested{"map"}, Need::optional, Rule::any, "",
     "a body between the manipulators on the world axis (`mount`) *(added)*"},
    {"hand", Nested{"list of maps"}, Need::optional, Rule::any, "",
     "external forces by hand on a manipulator or the load *(added)*"},
    {"safety", Nested{"map"}, Need::optional, Rule::any, "", "the fail-safe layer *(added)*"},
    {"plant", Nested{"map"}, Need::optional, Rule::any, "",
     "what simulates the manipulators; default the built-in RK4 plant *(added)*"},
    {"observer_space", Nested{"`robot` or `function`"}, Need::optional, Rule::any, "",
     "where the disturbance observers are: robot (default), each node's DOB; function, one "
     "DOB per function in the coordinator (thesis §5.6.2) *(added)*"},
    {"link", Nested{"map"}, Need::optional, Rule::any, "",
     "a network link between two sites: delay, jitter and loss of the samples between the "
     "coordinator and the nodes on the other site; default none *(added)*"},
    {"delay_compensation", Nested{"`none` or `tdpa`"}, Need::optional, Rule::any, "",
     "how the coordinator's ports of the link are kept passive: none (default), or tdpa, the "
     "time-domain passivity approach; tdpa needs `link` *(added)*"},
};

// ---------------------------------------------------------------- link

// The link's own map holds the direction keys (for both directions) and
// these; `states` and `commands` take the direction keys again, each
// defaulting to the link's value.
inline constexpr Field<LinkDirectionSpec> kLinkDirectionFields[] = {
    {"delay_s", &LinkDirectionSpec::delay_s, Need::optional, Rule::nonnegative, "s",
     "one-way delay of a sample that crosses"},
    {"jitter_s", &LinkDirectionSpec::jitter_s, Need::optional, Rule::nonnegative, "s",
     "standard deviation σ of the delay's normal jitter, clamped to ±3σ (the delay at least 0)"},
    {"loss", &LinkDirectionSpec::loss, Need::optional, Rule::any, "",
     "probability that a sample is lost, in [0, 1); drawn per sample, independent of the jitter"},
};

inline constexpr Field<LinkSpec> kLinkFields[] = {
    {"seed", Nested{"integer ≥ 0"}, Need::optional, Rule::any, "",
     "the link's random draws; the same seed, the same fate of every sample; default 1"},
    {"states", Nested{"map"}, Need::optional, Rule::any, "",
     "the remote nodes' states to the coordinator: delay_s, jitter_s, loss of their own, each "
     "defaulting to the link's"},
    {"commands", Nested{"map"}, Need::optional, Rule::any, "",
     "the coordinator's commands to the remote nodes: delay_s, jitter_s, loss of their own, "
     "each defaulting to the link's"},
    {"between", Nested{"two lists of process names"}, Need::optional, Rule::any, "",
     "each site's processes: function_coordinator (required), plant_sim, `<id>_node` of every "
     "manipulator, each on one site; default: the coordinator and the master-role nodes on the "
     "first, the other nodes and plant_sim on the second"},
    {"spikes", Nested{"list of maps"}, Need::optional, Rule::any, "",
     "times during which the delay (both directions) is another"},
    {"own_state_correction", &LinkSpec::own_state_correction, Need::optional, Rule::any, "",
     "each node corrects the coordinator's command for its own state since the one the "
     "coordinator used, by the command's own gains (docs/control.md, \"Delay\"); false: as sent"},
};

inline constexpr Field<DelaySpikeSpec> kDelaySpikeFields[] = {
    {"at_s", &DelaySpikeSpec::at_s, Need::required, Rule::nonnegative, "s", "when it begins"},
    {"for_s", &DelaySpikeSpec::for_s, Need::required, Rule::positive, "s", "how long it lasts"},
    {"delay_s", &DelaySpikeSpec::delay_s, Need::required, Rule::nonnegative, "s",
     "the one-way delay during [at_s, at_s + for_s), in place of delay_s (jitter still added)"},
};

// ---------------------------------------------------------------- plant

inline constexpr Field<PlantSpec> kPlantEngineFields[] = {
    {"engine", Nested{"`rk4` or `mujoco`"}, Need::optional, Rule::any, "",
     "rk4 (default): independent 1-DOF axes; mujoco: the manipulators are joints of `model`"},
    {"model", &PlantSpec::model, Need::optional, Rule::nonempty, "",
     "mujoco: the MJCF file of its one mechanism (named after the file's stem), relative to "
     "the scenario file's directory; this or `mechanisms` for mujoco"},
    {"mechanisms", Nested{"list of maps"}, Need::optional, Rule::any, "",
     "mujoco: the mechanisms, each its own model (two pantographs: master and slave); this or "
     "`model`"},
    {"kind", Nested{"`pantograph` or `platform`"}, Need::optional, Rule::any, "",
     "mujoco: pantograph (default), or platform: `model` is the three-legged platform "
     "(models/three_legged.xml), its prismatic legs the manipulators *(added)*"},
    {"platform_load", Nested{"map"}, Need::optional, Rule::any, "",
     "kind platform: what acts on the platform's centre *(added)*"},
};

// ---------------------------------------------------------------- plant.platform_load

inline constexpr Field<PlatformLoadSpec> kPlatformLoadFields[] = {
    {"force_z_N", Nested{"signal"}, Need::optional, Rule::any, "",
     "a force along world z on the platform's centre, N (default 0)"},
    {"torque_x_Nm", Nested{"signal"}, Need::optional, Rule::any, "",
     "a torque about world x, N·m (default 0)"},
    {"torque_y_Nm", Nested{"signal"}, Need::optional, Rule::any, "",
     "a torque about world y, N·m (default 0)"},
};

// ---------------------------------------------------------------- plant.mechanisms[k]

inline constexpr Field<MechanismSpec> kMechanismFields[] = {
    {"name", &MechanismSpec::name, Need::required, Rule::identifier, "",
     "unique; names the trace columns `tip_x_<name>`, `tip_y_<name>` and manipulators' "
     "`mechanism`"},
    {"model", &MechanismSpec::model, Need::required, Rule::nonempty, "",
     "the MJCF file (a pantograph: MujocoPlant's contract), relative to the scenario file"},
    {"operator", Nested{"map"}, Need::optional, Rule::any, "",
     "the operator's hand on the tip, in task space"},
    {"wall", Nested{"map"}, Need::optional, Rule::any, "",
     "a wall in the plane that the tip meets"},
    {"workspace", Nested{"map"}, Need::optional, Rule::any, "",
     "the tip's working rectangle: with safety.limits its position limit (a virtual wall, "
     "safety.wall_*); plotted, in summary.json"},
};

inline constexpr Field<TipOperatorSpec> kTipOperatorFields[] = {
    {"stiffness_N_per_m", &TipOperatorSpec::stiffness_N_per_m, Need::required, Rule::nonnegative,
     "N/m", "hand stiffness C_h, both axes"},
    {"damping_Ns_per_m", &TipOperatorSpec::damping_Ns_per_m, Need::required, Rule::nonnegative,
     "N·s/m", "hand damping D_h, both axes"},
    {"intent_x", Nested{"signal, position"}, Need::required, Rule::any, "",
     "where the hand wants the tip, x_h(t)"},
    {"intent_y", Nested{"signal, position"}, Need::required, Rule::any, "", "and y_h(t)"},
};

inline constexpr Field<TipWallSpec> kTipWallFields[] = {
    {"stiffness_N_per_m", &TipWallSpec::stiffness_N_per_m, Need::required, Rule::nonnegative, "N/m",
     "contact stiffness C_e"},
    {"damping_Ns_per_m", &TipWallSpec::damping_Ns_per_m, Need::optional, Rule::nonnegative, "N·s/m",
     "contact damping D_e"},
    {"x_m", &TipWallSpec::x_m, Need::required, Rule::finite, "m", "a point of the face"},
    {"y_m", &TipWallSpec::y_m, Need::required, Rule::finite, "m", "a point of the face"},
    {"normal_x", &TipWallSpec::normal_x, Need::required, Rule::finite, "",
     "the face's normal, from the wall into free space (scaled to unit length)"},
    {"normal_y", &TipWallSpec::normal_y, Need::required, Rule::finite, "",
     "not both 0; the start tip on the free side"},
};

inline constexpr Field<WorkspaceSpec> kWorkspaceFields[] = {
    {"x_min_m", &WorkspaceSpec::x_min_m, Need::required, Rule::finite, "m", "left edge"},
    {"x_max_m", &WorkspaceSpec::x_max_m, Need::required, Rule::finite, "m",
     "right edge, above x_min_m"},
    {"y_min_m", &WorkspaceSpec::y_min_m, Need::required, Rule::finite, "m", "lower edge"},
    {"y_max_m", &WorkspaceSpec::y_max_m, Need::required, Rule::finite, "m",
     "upper edge, above y_min_m"},
};

// ---------------------------------------------------------------- manipulators[i]

// The plant's keys sit in the manipulator's own map (the true, simulated
// manipulator); `nominal` takes the same keys for the node's model, each
// defaulting to the plant's value.
inline constexpr Field<control::ManipulatorParams> kPlantFields[] = {
    {"mass_kg", &control::ManipulatorParams::mass_kg, Need::required, Rule::positive, "kg",
     "moving mass M"},
    {"force_constant_N_per_A", &control::ManipulatorParams::force_constant_N_per_A, Need::required,
     Rule::positive, "N/A", "motor force constant K_t"},
    {"viscous_friction_Ns_per_m", &control::ManipulatorParams::viscous_friction_Ns_per_m,
     Need::optional, Rule::nonnegative, "N·s/m", "viscous friction B"},
    {"coulomb_friction_N", &control::ManipulatorParams::coulomb_friction_N, Need::optional,
     Rule::nonnegative, "N", "Coulomb friction F_c"},
};

inline constexpr Field<ManipulatorSpec> kManipulatorFields[] = {
    {"id", &ManipulatorSpec::id, Need::required, Rule::identifier, "",
     "unique; names the trace columns and the node"},
    {"role", Nested{"`master` or `slave`"}, Need::required, Rule::any, "",
     "a master carries the operator, a slave the tool"},
    {"current_limit_A", &ManipulatorSpec::current_limit_A, Need::required, Rule::positive, "A",
     "the drive saturates the current here"},
    {"initial_position_m", &ManipulatorSpec::initial_position_m, Need::optional, Rule::finite, "m",
     "position at t = 0; inside the workspace"},
    {"encoder_resolution_m", &ManipulatorSpec::encoder_resolution_m, Need::optional,
     Rule::nonnegative, "m", "encoder quantum; 0 is an ideal encoder *(added)*"},
    {"brake_damping_Ns_per_m", &ManipulatorSpec::brake_damping_Ns_per_m, Need::optional,
     Rule::nonnegative, "N·s/m",
     "the drive's dynamic braking in SAFE (windings shorted: K_t²/R at the tip), a force "
     "−b·ẋ; 0 (default): it coasts *(added)*"},
    {"nominal", Nested{"map"}, Need::optional, Rule::any, "",
     "the node's model: the plant's keys, each defaulting to the plant's value"},
    {"observer", Nested{"map"}, Need::optional, Rule::any, "", "the node's observer cutoffs"},
    {"workspace_min_m", &ManipulatorSpec::workspace_min_m, Need::optional, Rule::finite, "m",
     "this manipulator's lower wall; default safety.workspace_min_m *(added)*"},
    {"workspace_max_m", &ManipulatorSpec::workspace_max_m, Need::optional, Rule::finite, "m",
     "this manipulator's upper wall; default safety.workspace_max_m *(added)*"},
    {"mount", Nested{"map"}, Need::optional, Rule::any, "",
     "where its coordinate lies on the load's world axis; default origin 0, direction +1 "
     "*(added)*"},
    {"joint", Nested{"`prismatic` or `revolute`"}, Need::optional, Rule::any, "",
     "prismatic (default): x in m; revolute: x in rad, the plant's and nominal keys read as "
     "kg·m², N·m/A, N·m·s/rad, N·m; required revolute on a mujoco plant *(added)*"},
    {"actuator", &ManipulatorSpec::actuator, Need::optional, Rule::any, "",
     "mujoco: the model's actuator that drives it, one per manipulator; required for mujoco "
     "*(added)*"},
    {"mechanism", &ManipulatorSpec::mechanism_name, Need::optional, Rule::any, "",
     "mujoco: the name of the mechanism it drives; required with more than one *(added)*"},
    {"drive", &ManipulatorSpec::drive, Need::optional, Rule::identifier, "",
     "how its node reaches it: `dds` (default: plant_sim over DDS), `local` (the node simulates "
     "it in process; not where the plant couples it to another site), or a drive its node "
     "executable registers *(added)*"},
};

inline constexpr Field<MountSpec> kMountFields[] = {
    {"origin_m", &MountSpec::origin_m, Need::optional, Rule::finite, "m",
     "world position of its x = 0"},
    {"direction", &MountSpec::direction, Need::optional, Rule::any, "",
     "+1 or -1: its +x along or against the world axis"},
};

inline constexpr Field<control::ObserverCutoffs> kObserverFields[] = {
    {"velocity_cutoff_rad_s", &control::ObserverCutoffs::velocity_cutoff_rad_s, Need::optional,
     Rule::positive, "rad/s", "velocity filter"},
    {"dob_cutoff_rad_s", &control::ObserverCutoffs::dob_cutoff_rad_s, Need::optional,
     Rule::positive, "rad/s", "disturbance observer"},
    {"rfob_cutoff_rad_s", &control::ObserverCutoffs::rfob_cutoff_rad_s, Need::optional,
     Rule::positive, "rad/s", "reaction force observer"},
};

// ---------------------------------------------------------------- functions[j]

inline constexpr Field<control::FunctionConfig> kFunctionFields[] = {
    {"name", &control::FunctionConfig::name, Need::required, Rule::nonempty, "",
     "unique; names the trace column `eps_<name>`"},
    {"kind", Nested{"`position`, `force` or `impedance`"}, Need::required, Rule::any, "",
     "what the function's value is"},
    {"coefficients", Nested{"list of numbers"}, Need::required, Rule::any, "",
     "the row of T, one finite number per manipulator; a function with `maps` may leave it "
     "out (all 0)"},
    {"reference", Nested{"signal"}, Need::optional, Rule::any, "",
     "the function's reference; default constant 0; none for an impedance function"},
    {"controller", Nested{"map"}, Need::required, Rule::any, "", "the function's controller"},
    {"maps", Nested{"list of maps"}, Need::optional, Rule::any, "",
     "nonlinear terms c·ζ(q) added to T_j x (position and force functions) *(added)*"},
    {"tip_reference", Nested{"map"}, Need::optional, Rule::any, "",
     "a position function's reference as a motor angle: the inverse kinematics of a tip path "
     "(thesis §5.5.1); instead of `reference` *(added)*"},
    {"dob_cutoff_rad_s", &control::FunctionConfig::dob_cutoff_rad_s, Need::optional,
     Rule::nonnegative, "rad/s",
     "observer_space function only: the cutoff of the function's DOB; default the smallest "
     "`observer.dob_cutoff_rad_s` of the manipulators in its row *(added)*"},
};

// A tip path's inverse kinematics (control::TipPathReference); the lengths
// are the pantograph's, kinematics.hpp's PantographGeometry.
inline constexpr Field<control::PantographGeometry> kTipReferenceFields[] = {
    {"motor", Nested{"`theta1` or `theta5`"}, Need::required, Rule::any, "",
     "whose angle the reference is (rad)"},
    {"x", Nested{"signal"}, Need::required, Rule::any, "", "the tip path's x(t), m"},
    {"y", Nested{"signal"}, Need::required, Rule::any, "",
     "and y(t), m; in the working mode (inverse() defined) at every tick"},
    {"a1_m", &control::PantographGeometry::a1_m, Need::optional, Rule::positive, "m",
     "link a1, motor 1 to elbow P5"},
    {"a2_m", &control::PantographGeometry::a2_m, Need::optional, Rule::positive, "m",
     "link a2, elbow P5 to tip P4"},
    {"a3_m", &control::PantographGeometry::a3_m, Need::optional, Rule::positive, "m",
     "link a3, elbow P3 to tip P4"},
    {"a4_m", &control::PantographGeometry::a4_m, Need::optional, Rule::positive, "m",
     "link a4, motor 2 to elbow P3"},
    {"a5_m", &control::PantographGeometry::a5_m, Need::optional, Rule::positive, "m",
     "link a5, the base"},
};

inline constexpr Field<MapSpec> kMapFields[] = {
    {"type", Nested{"`pantograph_tip`"}, Need::required, Rule::any, "",
     "ζ = the pantograph's tip coordinate (kinematics.hpp)"},
    {"axis", Nested{"`x` or `y`"}, Need::required, Rule::any, "", "which tip coordinate (m)"},
    {"joints", Nested{"list of 2 manipulator ids"}, Need::required, Rule::any, "",
     "the manipulators whose angles are θ1, θ5 (revolute)"},
    {"coefficient", &MapSpec::coefficient, Need::optional, Rule::finite, "", "c"},
    {"a1_m", &MapSpec::a1_m, Need::optional, Rule::positive, "m", "link a1, motor 1 to elbow P5"},
    {"a2_m", &MapSpec::a2_m, Need::optional, Rule::positive, "m", "link a2, elbow P5 to tip P4"},
    {"a3_m", &MapSpec::a3_m, Need::optional, Rule::positive, "m", "link a3, elbow P3 to tip P4"},
    {"a4_m", &MapSpec::a4_m, Need::optional, Rule::positive, "m", "link a4, motor 2 to elbow P3"},
    {"a5_m", &MapSpec::a5_m, Need::optional, Rule::positive, "m", "link a5, the base"},
    {"min_manipulability", &MapSpec::min_manipulability, Need::optional, Rule::nonnegative,
     "m²/rad²",
     "below this manipulability (the absolute determinant of the tip Jacobian) the coordinator HOLDs; 0: only where J is singular"},
};

// ---------------------------------------------------------------- phases[k]

inline constexpr Field<PhaseSpec> kPhaseFields[] = {
    {"name", &PhaseSpec::name, Need::required, Rule::identifier, "",
     "unique; the trace's `phase` column shows it"},
    {"functions", Nested{"list of function names"}, Need::required, Rule::any, "",
     "as many as manipulators, in priority order: the rows of T; full rank"},
    {"at_s", &PhaseSpec::at_s, Need::optional, Rule::nonnegative, "s",
     "when it begins, a tick boundary after the phase before; not on the first"},
    {"when", Nested{"map"}, Need::optional, Rule::any, "",
     "or: it begins when a signal crosses a value; not on the first"},
    {"ramp_s", &PhaseSpec::ramp_s, Need::optional, Rule::nonnegative, "s",
     "the accelerations are blended from the set before over this long"},
    {"keep_offset", &PhaseSpec::keep_offset, Need::optional, Rule::any, "",
     "position functions coming into force keep their offset from the reference (indexing, "
     "after a clutch) instead of returning to it"},
};

inline constexpr Field<PhaseWhen> kWhenFields[] = {
    {"signal", &PhaseWhen::signal, Need::required, Rule::nonempty, "",
     "`fhat_<id>` (N), `x_<id>` (m) or `eps_<function>`, as the coordinator sees it"},
    {"above", &PhaseWhen::above, Need::optional, Rule::finite, "",
     "it begins on the first tick the signal is above this"},
    {"below", &PhaseWhen::below, Need::optional, Rule::finite, "", "or below this"},
};

// A controller map is `type` and the keys its type takes.
inline constexpr Field<control::ControllerConfig> kControllerFields[] = {
    {"C", &control::ControllerConfig::C, Need::required, Rule::positive, "1/s",
     "sliding-surface slope"},
    {"D", &control::ControllerConfig::D, Need::required, Rule::positive, "1/s", "reaching rate"},
    {"Kp", &control::ControllerConfig::Kp, Need::required, Rule::nonnegative, "1/s²",
     "position gain"},
    {"Kd", &control::ControllerConfig::Kd, Need::required, Rule::nonnegative, "1/s or m/(s·N)",
     "velocity gain (pd, 1/s); gain on the force error's rate (force_pd, m/(s·N))"},
    {"Ku", &control::ControllerConfig::Ku, Need::required, Rule::fraction, "",
     "discrete SMC increment gain"},
    {"Kf", &control::ControllerConfig::Kf, Need::required, Rule::positive, "m/(s²·N)",
     "force gain"},
    {"derivative_cutoff_rad_s", &control::ControllerConfig::derivative_cutoff_rad_s, Need::required,
     Rule::positive, "rad/s",
     "cutoff g_d of the force error's rate filter g_d s/(s + g_d) (backward Euler)"},
    {"limit", &control::ControllerConfig::limit, Need::optional, Rule::positive, "m/s²",
     "bound on the function-space acceleration"},
    {"virtual_mass_kg", &control::ControllerConfig::virtual_mass_kg, Need::required, Rule::positive,
     "kg", "the virtual object's mass M_v"},
    {"virtual_damping_Ns_per_m", &control::ControllerConfig::virtual_damping_Ns_per_m,
     Need::required, Rule::nonnegative, "N·s/m", "its damping B_v"},
    {"virtual_stiffness_N_per_m", &control::ControllerConfig::virtual_stiffness_N_per_m,
     Need::optional, Rule::nonnegative, "N/m", "its spring K_v; 0 (default): inertia manipulation"},
    {"rest", &control::ControllerConfig::rest, Need::optional, Rule::finite, "m",
     "ε_0, the function's value where the spring is relaxed"},
};

struct ControllerShape {
  std::string_view type_name;
  control::ControllerType type;
  control::FunctionKind kind;            // the functions it controls
  std::array<std::string_view, 5> keys;  // kControllerFields keys; "" ends
  std::string_view doc;
};

inline constexpr ControllerShape kControllerShapes[] = {
    {"smc",
     control::ControllerType::smc,
     control::FunctionKind::position,
     {"C", "D", "limit"},
     "continuous sliding mode"},
    {"pd",
     control::ControllerType::pd,
     control::FunctionKind::position,
     {"Kp", "Kd", "limit"},
     "PD on the function error *(added)*"},
    {"force",
     control::ControllerType::force,
     control::FunctionKind::force,
     {"Kf", "limit"},
     "force control"},
    {"force_pd",
     control::ControllerType::force_pd,
     control::FunctionKind::force,
     {"Kf", "Kd", "derivative_cutoff_rad_s", "limit"},
     "force control with a filtered rate term, v = Kf e_F + Kd ė_F *(added)*"},
    {"smc_discrete",
     control::ControllerType::smc_discrete,
     control::FunctionKind::position,
     {"C", "D", "Ku", "limit"},
     "chattering-free discrete sliding mode *(added)*"},
    {"impedance",
     control::ControllerType::impedance,
     control::FunctionKind::impedance,
     {"virtual_mass_kg", "virtual_damping_Ns_per_m", "virtual_stiffness_N_per_m", "rest", "limit"},
     "virtual object M_v ε̈ + B_v ε̇ + K_v (ε − ε_0) = T_j F̂ (thesis §3.2)"},
};

// ---------------------------------------------------------------- signals

// A signal map is `type` and the keys its type takes. A signal's unit is
// that of what it drives: m for positions, N for forces (a force
// function's reference). Where a signal is a position (an operator's
// intent, an obstacle) a key may have a spelling of its own with the unit.
struct SignalField {
  Field<control::Signal> field;
  std::string_view position_key;  // "" when the key has no other spelling
};

inline constexpr SignalField kSignalFields[] = {
    {{"value", &control::Signal::value, Need::optional, Rule::finite, "m or N",
      "constant: the value; step: the value from at_s on"},
     "value_m"},
    {{"initial", &control::Signal::initial, Need::optional, Rule::finite, "m or N",
      "step: the value before at_s"},
     "initial_m"},
    {{"at_s", &control::Signal::at_s, Need::optional, Rule::nonnegative, "s",
      "step: when it steps; ramp: when it starts"},
     ""},
    {{"until_s", &control::Signal::until_s, Need::optional, Rule::any, "s",
      "ramp: when it stops, after at_s"},
     ""},
    {{"rate_per_s", &control::Signal::rate_per_s, Need::optional, Rule::finite, "(m or N)/s",
      "ramp: slope"},
     "rate_m_per_s"},
    {{"offset", &control::Signal::offset, Need::optional, Rule::finite, "m or N",
      "ramp: the value until at_s; sine, noise: the mean"},
     "offset_m"},
    {{"amplitude", &control::Signal::amplitude, Need::optional, Rule::finite, "m or N",
      "sine: the amplitude; noise: the samples' standard deviation, >= 0"},
     "amplitude_m"},
    {{"omega_rad_s", &control::Signal::omega_rad_s, Need::optional, Rule::nonnegative, "rad/s",
      "sine: angular frequency"},
     ""},
    {{"phase_rad", &control::Signal::phase_rad, Need::optional, Rule::finite, "rad",
      "sine: phase at t = 0"},
     ""},
    {{"bandwidth_hz", &control::Signal::bandwidth_hz, Need::optional, Rule::positive, "Hz",
      "noise: the samples' Nyquist frequency (they come every 1/(2 bandwidth_hz) s), at most "
      "1/(2 period_s)"},
     ""},
    {{"seed", &control::Signal::seed, Need::optional, Rule::nonnegative, "",
      "noise: a whole number 0 … 2^53; the same seed, the same noise in every process"},
     ""},
};

// One key of a signal type: which kSignalFields key, whether the type needs
// it, and a spelling that replaces the key's position spelling.
struct ShapeKey {
  std::string_view key;
  Need need = Need::optional;
  std::string_view position_key = {};
  Rule rule = Rule::any;  // any: the row's rule; else this type's own, stricter one
};

struct SignalShape {
  std::string_view type_name;
  control::SignalType type;
  std::array<ShapeKey, 4> keys;  // an empty key ends the list
};

// References and operator intents. A reference spells its keys plainly; an
// intent spells them with `_m` or plainly.
inline constexpr SignalShape kSignalShapes[] = {
    {"constant", control::SignalType::constant, {{{"value"}}}},
    {"step", control::SignalType::step, {{{"value", Need::required}, {"at_s"}, {"initial"}}}},
    {"ramp",
     control::SignalType::ramp,
     {{{"offset"}, {"rate_per_s", Need::required}, {"at_s"}, {"until_s"}}}},
    {"sine",
     control::SignalType::sine,
     {{{"offset"}, {"amplitude", Need::required}, {"omega_rad_s", Need::required}, {"phase_rad"}}}},
    {"noise",
     control::SignalType::noise,
     {{{"amplitude", Need::required, {}, Rule::nonnegative},
       {"bandwidth_hz", Need::required},
       {"seed"},
       {"offset"}}}},
};

// Obstacles x_e(t), spelled with `_m` only: a wall is a constant at offset_m.
inline constexpr SignalShape kObstacleShapes[] = {
    {"wall", control::SignalType::constant, {{{"value", Need::required, "offset_m"}}}},
    {"sine",
     control::SignalType::sine,
     {{{"offset", Need::required},
       {"amplitude", Need::required},
       {"omega_rad_s", Need::required},
       {"phase_rad"}}}},
};

// ---------------------------------------------------------------- operator, environment

inline constexpr Field<OperatorSpec> kOperatorFields[] = {
    {"manipulator", Nested{"id"}, Need::required, Rule::any, "", "the manipulator it holds"},
    {"stiffness_N_per_m", &OperatorSpec::stiffness_N_per_m, Need::required, Rule::nonnegative,
     "N/m", "hand stiffness C_h"},
    {"damping_Ns_per_m", &OperatorSpec::damping_Ns_per_m, Need::required, Rule::nonnegative,
     "N·s/m", "hand damping D_h"},
    {"intent", Nested{"signal, position"}, Need::required, Rule::any, "",
     "where the hand wants to be, x_h(t)"},
};

inline constexpr Field<EnvironmentSpec> kEnvironmentFields[] = {
    {"manipulator", Nested{"id"}, Need::required, Rule::any, "", "the manipulator it touches"},
    {"stiffness_N_per_m", &EnvironmentSpec::stiffness_N_per_m, Need::required, Rule::nonnegative,
     "N/m", "contact stiffness"},
    {"damping_Ns_per_m", &EnvironmentSpec::damping_Ns_per_m, Need::required, Rule::nonnegative,
     "N·s/m", "contact damping"},
    {"obstacle", Nested{"obstacle"}, Need::required, Rule::any, "",
     "the surface's position x_e(t)"},
};

// ---------------------------------------------------------------- load, hand

inline constexpr Field<LoadSpec> kLoadFields[] = {
    {"mass_kg", &LoadSpec::mass_kg, Need::required, Rule::positive, "kg", "the load's mass"},
    {"width_m", &LoadSpec::width_m, Need::required, Rule::nonnegative, "m",
     "its extent on the world axis; it fits between the arms at t = 0"},
    {"stiffness_N_per_m", &LoadSpec::stiffness_N_per_m, Need::required, Rule::positive, "N/m",
     "stiffness of each face's contact (compression only)"},
    {"damping_Ns_per_m", &LoadSpec::damping_Ns_per_m, Need::optional, Rule::nonnegative, "N·s/m",
     "damping of each face's contact"},
    {"initial_position_m", &LoadSpec::initial_position_m, Need::optional, Rule::finite, "m",
     "its centre at t = 0, world axis; touching no arm"},
};

inline constexpr Field<HandSpec> kHandFields[] = {
    {"on", Nested{"id or `load`"}, Need::required, Rule::any, "",
     "the manipulator it pushes (along its x) or the load (along the world axis)"},
    {"force", Nested{"signal"}, Need::required, Rule::any, "", "the force, N"},
    {"from_s", &HandSpec::from_s, Need::optional, Rule::nonnegative, "s", "when it starts"},
    {"to_s", &HandSpec::to_s, Need::optional, Rule::any, "s",
     "when it lets go, after from_s; default never"},
};

// ---------------------------------------------------------------- safety

inline constexpr Field<SafetySpec> kSafetyFields[] = {
    {"watchdog", &SafetySpec::watchdog, Need::optional, Rule::any, "",
     "graded watchdog on command and state age (realtime mode)"},
    {"hold_after_s", &SafetySpec::hold_after_s, Need::optional, Rule::positive, "s",
     "age that puts a node / the system in HOLD; default at least 3 periods"},
    {"safe_after_s", &SafetySpec::safe_after_s, Need::optional, Rule::positive, "s",
     "age after which a node and the drive command zero current (SAFE); above hold_after_s; "
     "default at least 50 periods"},
    {"hold_stiffness_per_s2", &SafetySpec::hold_stiffness_per_s2, Need::optional, Rule::positive,
     "1/s²", "a slave's HOLD loop around where HOLD began"},
    {"hold_damping_per_s", &SafetySpec::hold_damping_per_s, Need::optional, Rule::positive, "1/s",
     "damping of that loop"},
    {"ramp_s", &SafetySpec::ramp_s, Need::optional, Rule::positive, "s",
     "blending time of every mode change but braking (no acceleration step)"},
    {"brake_after_s", &SafetySpec::brake_after_s, Need::optional, Rule::nonnegative, "s",
     "a slave's watchdog HOLD this long, in the node's own ticks, brakes at once (the "
     "coordinator is taken for dead); from safe_after_s − hold_after_s on, never; default at "
     "least 5 periods"},
    {"brake_rate_rad_s", &SafetySpec::brake_rate_rad_s, Need::optional, Rule::positive, "rad/s",
     "that brake's critically damped rate"},
    {"reengage_rate_m_per_s", &SafetySpec::reengage_rate_m_per_s, Need::optional, Rule::positive,
     "m/s", "rate at which position functions return to their reference after HOLD"},
    {"limits", &SafetySpec::limits, Need::optional, Rule::any, "",
     "performance-limit functions on"},
    {"workspace_min_m", &SafetySpec::workspace_min_m, Need::optional, Rule::finite, "m",
     "lower virtual wall; initial positions inside"},
    {"workspace_max_m", &SafetySpec::workspace_max_m, Need::optional, Rule::finite, "m",
     "upper virtual wall; above workspace_min_m"},
    {"velocity_max_m_per_s", &SafetySpec::velocity_max_m_per_s, Need::optional, Rule::positive,
     "m/s", "velocity limit"},
    {"wall_stiffness_per_s2", &SafetySpec::wall_stiffness_per_s2, Need::optional, Rule::positive,
     "1/s²", "the walls' stiffness"},
    {"wall_damping_per_s", &SafetySpec::wall_damping_per_s, Need::optional, Rule::positive, "1/s",
     "the walls' and the velocity limit's damping"},
    {"force_limit_N", &SafetySpec::force_limit_N, Need::optional, Rule::positive_or_infinite, "N",
     "force functions' error clamped to ± this"},
    {"max_delay_s", &SafetySpec::max_delay_s, Need::optional, Rule::positive_or_infinite, "s",
     "with a link: a sample the coordinator or a remote node acts on older than this puts the "
     "system in HOLD (the slave holds, the master moves freely); default never"},
    {"reengage_after_s", &SafetySpec::reengage_after_s, Need::optional, Rule::nonnegative, "s",
     "with a link: after a delay HOLD, how long the age must stay at or below max_delay_s "
     "before re-engaging"},
    {"comment", Ignored{}, Need::optional, Rule::any, "", "a note; ignored"},
};

}  // namespace teleop::scenario::schema
