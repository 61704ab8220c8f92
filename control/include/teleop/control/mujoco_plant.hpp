// A multibody plant simulated by MuJoCo 2.2.2: the thesis's pantograph
// (§5.3–5.5, models/pantograph.xml) driven by motor torques over a control
// period, with an external force on its tip.
//
// The model contract (checked at construction, each miss a MujocoPlantError):
// - hinge joints `theta1`, `psi2`, `theta5`, `psi3` whose qpos are the angles
//   θ1, ψ2, θ5, ψ3 of kinematics.hpp (rad), and at qpos0 the linkage that
//   pose() makes of the model's own θ1, θ5 for the configured geometry
//   (joint anchors within 1 nm, passive angles within 1 nrad);
// - a site `tip` at P4 whose body has its centre of mass on the site (the
//   external force goes through xfrc_applied, which acts at that point);
// - an equality `loop` of type connect that closes the chain;
// - every mapped actuator a joint transmission with gear 1, so that its
//   control is the joint torque in N·m, positive turning the joint angle
//   positive (the generalised force of θ1 or θ5: τ = Jᵀ F).
//
// Real-time contract: advance(), reset(), set_tip_force() and the readouts
// are noexcept and allocate nothing (MuJoCo works in the mjData arena made
// at construction). Everything that can throw runs at setup. MuJoCo's global
// error and warning handlers are left as they are: its fatal errors (an
// exhausted arena) still end the process, and a warning still prints; a
// divergence that makes MuJoCo reset its data is reported by advance().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop/control/kinematics.hpp"
#include "teleop/control/mujoco_types.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/control/task_space.hpp"

namespace teleop::control {

// Which model actuator drives which manipulator index (the index into
// advance()'s torques and into the per-manipulator readouts and setters).
struct MujocoActuatorBinding {
  std::string actuator;
  std::size_t manipulator = 0;
};

struct MujocoPlantConfig {
  std::string model_path;
  // One binding per manipulator; the indices are 0 … size − 1, each once,
  // and no actuator appears twice. Unmapped actuators of the model stay at 0.
  std::vector<MujocoActuatorBinding> actuators;
  // The control period over which advance() holds the torques: exactly
  // substeps × the model's timestep (relative 1e-9).
  double period_s = 1e-3;
  int substeps = 10;
  // The geometry the model must match at qpos0 (kinematics.hpp's defaults
  // are the thesis's). It also turns start angles into passive angles.
  PantographGeometry geometry;
};

enum class MujocoStepStatus {
  ok,
  non_finite_torque,  // a non-finite torque was held at 0 N·m for the period
  diverged,           // MuJoCo found a bad acceleration and reset its data to qpos0
};

class MujocoPlant : public MujocoSimulation {
 public:
  // Loads the model (the plant owns its copy: the damping and friction
  // setters change it), maps the actuators, checks the model contract and
  // the period, and starts at the model's qpos0 at rest. Throws
  // MujocoPlantError: a missing file, MuJoCo's parser message, an unknown or
  // doubly mapped actuator, a bad index, a period that is not substeps ×
  // timestep, a model that breaks the contract above.
  explicit MujocoPlant(const MujocoPlantConfig& config);
  ~MujocoPlant();
  // A moved-from plant may only be destroyed or assigned to.
  MujocoPlant(MujocoPlant&&) noexcept;
  MujocoPlant& operator=(MujocoPlant&&) noexcept;
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  // The start configuration, at rest, from the motor angles: the passive
  // angles from pose(). It becomes the state reset() returns to. Throws
  // MujocoPlantError when pose() cannot assemble the loop at these angles.
  void set_start(const PantographAngles& motor_angles);

  // Back to the start at rest, time 0, zero tip force, with MuJoCo's solver
  // warm start cleared: a run after reset() repeats the first bit for bit.
  void reset() noexcept;

  // Holds torques_Nm[i] on manipulator i's joint (N·m; config.actuators.size()
  // entries) and the tip force over one period [t_s, t_s + period]:
  // `substeps` mj_step calls. The tip loads are evaluated before each one,
  // at t_s + s·period/substeps, from the tip state then.
  MujocoStepStatus advance(const double* torques_Nm, double t_s = 0.0) noexcept;

  // What acts on the tip in task space (task_space.hpp), added to
  // set_tip_force's force from the next advance() on. reset() keeps them.
  void set_tip_loads(const TipLoads& loads) noexcept { loads_ = loads; }
  // Hands on the motor joints: `on` is a manipulator index, the force a
  // torque on its joint (N·m, positive turning it positive), for from_s <=
  // t < to_s, evaluated before every substep as the tip loads are. Throws
  // MujocoPlantError for an index out of range. reset() keeps them.
  void set_joint_hands(std::vector<HandForce> hands);
  // The hands' torque on manipulator i's joint at t (N·m).
  double joint_hand_Nm(std::size_t i, double t_s) const noexcept;
  const TipLoads& tip_loads() const noexcept { return loads_; }
  // The tip from the motor angles and rates (pantograph_tip_state; the
  // site `tip` agrees with it within the loop closure). nullopt where the
  // Jacobian is undefined.
  std::optional<TipState> tip_state() const noexcept;
  PantographAngles motor_angles() const noexcept;  // qpos of theta1, theta5
  const PantographGeometry& geometry() const noexcept { return geometry_; }

  // External force ON the mechanism at the tip P4, in the plane's world
  // frame (N), held until changed or reset(). Non-finite components are
  // taken as 0.
  void set_tip_force(double fx_N, double fy_N) noexcept;

  // Per manipulator i (the joint its actuator drives), effective from the
  // next advance(). Throw MujocoPlantError naming the field for an index out
  // of range or a value that is not finite and ≥ 0.
  void set_joint_damping(std::size_t i, double damping_Nms_per_rad);  // τ = −b q̇
  void set_joint_friction_loss(std::size_t i, double friction_Nm);    // MuJoCo's dry friction
  // Rotor inertia added to the joint (kg·m²). It changes MuJoCo's constants
  // computed at qpos0 (mj_setConst), so the plant goes back to its start.
  void set_armature(std::size_t i, double armature_kg_m2);

  std::size_t manipulators() const noexcept { return bindings_.size(); }
  double joint_angle_rad(std::size_t i) const noexcept;       // qpos of manipulator i's joint
  double joint_velocity_rad_s(std::size_t i) const noexcept;  // qvel of it
  PlanarPoint tip() const noexcept;                           // site `tip`, world x, y (m)
  // |anchor in body1 − anchor in body2| of `loop`, in world coordinates (m).
  double loop_closure_violation_m() const noexcept;
  // time_s(), period_s(), substeps(), model(), data(): MujocoSimulation's.

 private:
  struct Binding {
    int actuator = -1;
    int joint = -1;
    int qpos = -1;
    int dof = -1;
  };

  void map_actuators(const MujocoPlantConfig& config);
  void find_contract_ids();
  void check_assembly() const;
  void update_positions() noexcept;
  const Binding& binding(std::size_t i, const char* field) const;

  PantographGeometry geometry_;
  std::vector<Binding> bindings_;  // by manipulator index
  void apply_tip_force(double t_s) noexcept;

  int qpos_theta1_ = -1, qpos_psi2_ = -1, qpos_theta5_ = -1, qpos_psi3_ = -1;
  int dof_theta1_ = -1, dof_theta5_ = -1;
  int tip_site_ = -1, tip_body_ = -1, loop_eq_ = -1;
  std::vector<double> start_qpos_;  // nq entries, sized at construction
  double tip_force_N_[2] = {0.0, 0.0};
  TipLoads loads_;
  std::vector<HandForce> hands_;
};

// One mechanism of a MujocoJointPlant: its own model (a pantograph, the
// contract of MujocoPlant), geometry and task-space loads on its tip.
struct MujocoMechanism {
  std::string name;
  std::string model_path;
  PantographGeometry geometry;
  TipLoads loads;
};

// One manipulator of a MujocoJointPlant: the joint its actuator drives in
// one of the mechanisms, with the drive's scenario parameters read for a
// revolute joint.
struct MujocoJoint {
  std::string actuator;                    // the MJCF actuator (gear 1, a motor joint)
  double torque_constant_Nm_per_A = 0.0;   // τ = K_t I
  double damping_Nms_per_rad = 0.0;        // the joint's damping, τ = −b q̇
  double friction_loss_Nm = 0.0;           // MuJoCo's dry friction on the joint
  double armature_kg_m2 = 0.0;             // the rotor inertia added to the joint
  double brake_damping_Nms_per_rad = 0.0;  // added to the damping while braking
  double initial_angle_rad = 0.0;          // the motor angle at t = 0
  double encoder_resolution_rad = 0.0;     // 0: ideal encoder
  std::size_t mechanism = 0;               // index into MujocoJointPlantConfig::mechanisms
};

struct MujocoJointPlantConfig {
  std::vector<MujocoMechanism> mechanisms;  // each driven by at least one joint
  std::vector<MujocoJoint> joints;          // manipulator i is joints[i]
  double period_s = 1e-3;
  int substeps = 10;
  // Hands on the joints: `on` a manipulator index (kOnLoad refused), a
  // torque on its joint (N·m).
  std::vector<HandForce> hands;
};

// control::Plant over one MujocoPlant per mechanism: manipulator i is the
// motor joint of joints[i].actuator in its mechanism, x its angle (rad), v
// its rate (rad/s), the current turned into torque by K_t. The mechanisms
// do not touch each other: each integrates its own model over the period.
// Every actuator of a model drives one of the joints (a passive motor is
// refused).
//
// The truth of a joint carries, as f_ext, the torque the tip loads put on it
// at t: (Jᵀ F)_joint with F = tip_forces(loads, t, tip state) of its
// mechanism, the force the first substep of advance(t) applies, plus the
// hands' torque on it (also f_hand).
class MujocoJointPlant final : public Plant {
 public:
  // Throws MujocoPlantError as MujocoPlant does (a field `joints[i].…` for a
  // bad parameter, `mechanisms[k].…` for a bad mechanism, `start` where a
  // loop cannot close at the start angles).
  explicit MujocoJointPlant(const MujocoJointPlantConfig& config);

  std::size_t size() const noexcept override { return joints_.size(); }
  double measured_position(std::size_t i) const noexcept override;
  PlantTruthSample truth(std::size_t i, double t_s) const noexcept override;
  void advance(double t_s, const double* currents_A) noexcept override;
  void set_braking(std::size_t i, bool on) noexcept override;

  // Periods MuJoCo reported a divergence in (it reset that model to qpos0).
  std::uint64_t diverged_periods() const noexcept { return diverged_; }
  std::size_t mechanisms() const noexcept { return plants_.size(); }
  // Manipulator i's mechanism, and whether it drives that pantograph's θ5
  // (else θ1).
  std::size_t mechanism_of(std::size_t i) const noexcept { return lanes_[i].mechanism; }
  bool drives_theta5(std::size_t i) const noexcept { return lanes_[i].theta5; }
  const MujocoPlant& mechanism(std::size_t k = 0) const noexcept { return plants_[k]; }
  // The loads on mechanism k's tip at t in its state now (zero forces where
  // its Jacobian is undefined).
  TipForces tip_forces_at(std::size_t k, double t_s) const noexcept;

 private:
  void add_mechanism(const MujocoJointPlantConfig& config, std::size_t k);

  struct Lane {
    std::size_t mechanism = 0;
    std::size_t local = 0;  // the manipulator index inside that MujocoPlant
    bool theta5 = false;    // drives θ5 (else θ1)
  };

  std::vector<MujocoPlant> plants_;
  std::vector<MujocoJoint> joints_;
  std::vector<Lane> lanes_;                      // by manipulator
  std::vector<std::vector<double>> torques_Nm_;  // per mechanism, sized at construction
  std::array<bool, kMaxManipulators> braking_{};
  std::uint64_t diverged_ = 0;
};

}  // namespace teleop::control
