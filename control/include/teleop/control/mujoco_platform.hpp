// The thesis's three-legged platform (§5.6, fig. 5-18; models/three_legged.xml)
// simulated by MuJoCo 2.2.2: a 3-RPS parallel platform whose three prismatic
// legs are the manipulators, driven by force along the leg over a control
// period, with loads on the platform and hands on the legs.
//
// The model contract (checked at construction, each miss a MujocoPlantError
// naming the field):
// - one actuator per leg and no other (the model's actuator count is the
//   number of legs), three legs; each a joint transmission on a slide joint
//   with gear 1, so that its control is the force along the leg in N,
//   positive extending it, and its joint's qpos the leg's extension (m);
// - a body `platform` with a site `platform_centre` at its centre of mass
//   (the platform load goes through xfrc_applied, which acts there);
// - for each leg a connect equality between the body its slide moves and
//   `platform` (the spherical joint at the leg's top); every connect of the
//   model closed within 1 nm at qpos0.
//
// Real-time contract: advance(), truth(), set_braking(), reset() and the
// readouts are noexcept and allocate nothing (MuJoCo works in the mjData
// arena made at construction). MuJoCo's global error and warning handlers
// are left as they are (see mujoco_plant.hpp); a divergence that makes
// MuJoCo reset its data is counted by diverged_periods().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/control/function_space.hpp"
#include "teleop/control/mujoco_types.hpp"
#include "teleop/control/plant.hpp"
#include "teleop/control/signal.hpp"

namespace teleop::control {

// What acts on the platform's centre (world frame), each a Signal of t:
// a force along z (N) and torques about world x and y (N·m). Each is
// constant 0 by default.
struct PlatformLoad {
  Signal force_z_N;
  Signal torque_x_Nm;
  Signal torque_y_Nm;
  // All three constant 0 (the default).
  bool empty() const noexcept;
};

// One leg of the platform: the actuator on its slide joint, with the drive's
// scenario parameters read for a prismatic joint.
struct MujocoLeg {
  std::string actuator;                    // the MJCF actuator on the leg's slide joint
  double force_constant_N_per_A = 0.0;     // F = K I, > 0
  double viscous_friction_Ns_per_m = 0.0;  // the slide joint's damping, >= 0
  double friction_loss_N = 0.0;            // MuJoCo's dry friction on the slide, >= 0
  double armature_kg = 0.0;                // the drive's rotor mass reflected on the slide, >= 0
  double brake_damping_Ns_per_m = 0.0;     // added to the damping while braking, >= 0
  double encoder_resolution_m = 0.0;       // 0: ideal
};

struct MujocoPlatformConfig {
  std::string model_path;
  std::vector<MujocoLeg> legs;  // manipulator i is legs[i]; exactly one per model actuator
  PlatformLoad load;
  // `on` is a leg index (kOnLoad is refused): a force along that leg, N,
  // positive extending it, for from_s <= t < to_s.
  std::vector<HandForce> hands;
  double period_s = 1e-4;
  int substeps = 1;  // period_s == substeps × the model's timestep (relative 1e-9)
};

// The platform relative to its assembly (qpos0): the height of its centre
// (m), and its tilt as the rotation about world x (roll) then world y
// (pitch) that turns the assembled normal into the present one:
// n = (cos roll sin pitch, −sin roll, cos roll cos pitch). The rotation
// about the normal (the mechanism's parasitic yaw) is left out. For small
// angles the plane through the attachment points is z_i = z + roll·y_i −
// pitch·x_i.
struct PlatformPose {
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

class MujocoPlatformPlant final : public Plant, public MujocoSimulation {
 public:
  // Loads the model (the plant owns its copy: the legs' damping, friction
  // and armature are written into it), maps the legs, checks the model
  // contract, the parameters, the hands and the period, and starts at qpos0
  // at rest. Throws MujocoPlantError.
  explicit MujocoPlatformPlant(const MujocoPlatformConfig& config);
  ~MujocoPlatformPlant() override;
  // A moved-from plant may only be destroyed or assigned to.
  MujocoPlatformPlant(MujocoPlatformPlant&&) noexcept;
  MujocoPlatformPlant& operator=(MujocoPlatformPlant&&) noexcept;
  MujocoPlatformPlant(const MujocoPlatformPlant&) = delete;
  MujocoPlatformPlant& operator=(const MujocoPlatformPlant&) = delete;

  std::size_t size() const noexcept override { return legs_.size(); }
  // Leg i's extension from the assembly (m), rounded to the nearest multiple
  // of its encoder_resolution_m (itself for an ideal encoder).
  double measured_position(std::size_t i) const noexcept override;
  // x, v: leg i's slide. f_hand_N: the hands' forces on leg i at t. f_ext_N:
  // those plus leg i's share of the platform load at t (load_shares at the
  // pose now), what the first substep of advance(t) applies.
  PlantTruthSample truth(std::size_t i, double t_s) const noexcept override;
  // Holds F_i = K_i I_i (a non-finite current as 0) on each leg over
  // [t_s, t_s + period]: `substeps` mj_step calls, the hands (on the slide's
  // dof) and the platform load (on its centre of mass) evaluated before
  // each one at t_s + s·period/substeps.
  void advance(double t_s, const double* currents_A) noexcept override;
  // The slide's damping becomes viscous friction + brake damping while on.
  void set_braking(std::size_t i, bool on) noexcept override;

  PlatformPose platform_pose() const noexcept;
  // The largest gap of the model's connects (m), world coordinates.
  double loop_closure_violation_m() const noexcept;

  // The forces along the legs (N, positive extending) equivalent to the
  // wrench w = (f_z, τ_x, τ_y) on the platform's centre at the pose now:
  // f = Aᵀ w, with A = ∂(z, roll, pitch)/∂(x1, x2, x3), so that f·δx = w·δp
  // (virtual work). Leg forces f put the wrench w on the platform, and a
  // load w on the platform pushes on leg i as an external force f_i (the
  // legs hold it still with −f). A comes from the small-angle plane through
  // the three attachment points, z_i = z + roll·y_i − pitch·x_i with
  // (x_i, y_i) the attachment point relative to the centre (world x, y, at
  // the pose now), and takes a leg's extension as its attachment point's
  // rise: it neglects the legs' tilt (79 µrad at strokes of 1 mm, its
  // cosine 3e-9 off 1) and the terms of second order in the platform's
  // tilt (relative error of order roll², pitch²). Zeros where the three points are collinear.
  std::array<double, 3> load_shares(double f_z_N, double tau_x_Nm, double tau_y_Nm) const noexcept;

  // The small-angle map from the legs' extensions to the platform's pose at
  // the pose now: p = A x with A = M⁻¹, M's rows (1, y_i, −x_i) as in
  // load_shares (the plane through the attachment points, each risen by
  // its leg's extension). Row-major (z; roll; pitch) × (x1, x2, x3); zeros
  // where the points are collinear. At the assembly it is what a recorder
  // that sees only the legs makes of their extensions.
  std::array<double, 9> pose_from_extensions() const noexcept;

  // Back to qpos0 at rest, time 0, brakes released, no divergence counted,
  // MuJoCo's warm start cleared: a run after reset() repeats the first bit
  // for bit.
  void reset() noexcept;
  // Periods MuJoCo reported a divergence in (it reset its data to qpos0).
  std::uint64_t diverged_periods() const noexcept { return diverged_; }
  // time_s(), period_s(), substeps(), model(), data(): MujocoSimulation's.

 private:
  struct Leg {
    MujocoLeg params;
    int actuator = -1;
    int body = -1;  // the body the slide moves
    int qpos = -1;
    int dof = -1;
    int connect = -1;       // the equality joining it to the platform
    int platform_side = 0;  // 0 or 1: which of the connect's anchors is on the platform
  };

  void map_legs(const MujocoPlatformConfig& config);
  void find_platform();
  void find_connects();
  void check_hands() const;
  void apply_loads(double t_s) noexcept;
  double hand_force(std::size_t i, double t_s) const noexcept;
  void attachment(std::size_t i, double out[3]) const noexcept;
  bool plane_transpose(Eigen::Matrix3d& mt) const noexcept;

  std::vector<Leg> legs_;  // by manipulator index
  PlatformLoad load_;
  std::vector<HandForce> hands_;
  int platform_body_ = -1;
  int centre_site_ = -1;
  double centre0_z_m_ = 0.0;      // the centre's height at qpos0
  double platform0_mat_[9] = {};  // the platform's orientation at qpos0
  std::array<bool, kMaxManipulators> braking_{};
  std::uint64_t diverged_ = 0;
};

}  // namespace teleop::control
