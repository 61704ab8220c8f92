#include "teleop/control/mujoco_platform.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <Eigen/Dense>
#include <mujoco/mujoco.h>

#include "mujoco_common.hpp"
#include "teleop/control/text.hpp"

namespace teleop::control {
namespace {

using mujoco_detail::fail;

// How closely the connects must be closed at qpos0.
constexpr double kAssemblyTolerance_m = 1e-9;
constexpr std::size_t kLegs = 3;

bool is_zero(const Signal& s) noexcept { return s.type == SignalType::constant && s.value == 0.0; }

std::string leg_field(std::size_t i, const char* key) {
  return "legs[" + std::to_string(i) + "]." + key;
}

void check_leg(const MujocoLeg& leg, std::size_t i) {
  if (!(std::isfinite(leg.force_constant_N_per_A) && leg.force_constant_N_per_A > 0.0)) {
    fail(leg_field(i, "force_constant_N_per_A") + ": expected a finite number > 0, got " +
         format_number(leg.force_constant_N_per_A));
  }
  const std::pair<const char*, double> non_negative[] = {
      {"viscous_friction_Ns_per_m", leg.viscous_friction_Ns_per_m},
      {"friction_loss_N", leg.friction_loss_N},
      {"armature_kg", leg.armature_kg},
      {"brake_damping_Ns_per_m", leg.brake_damping_Ns_per_m},
      {"encoder_resolution_m", leg.encoder_resolution_m}};
  for (const auto& [key, value] : non_negative) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      fail(leg_field(i, key) + ": expected a finite number ≥ 0, got " + format_number(value));
    }
  }
}

std::string name_of(const mjModel* m, mjtObj type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name != nullptr ? name : "(unnamed)";
}

}  // namespace

bool PlatformLoad::empty() const noexcept {
  return is_zero(force_z_N) && is_zero(torque_x_Nm) && is_zero(torque_y_Nm);
}

MujocoPlatformPlant::MujocoPlatformPlant(const MujocoPlatformConfig& config)
    : MujocoSimulation(config.model_path, config.period_s, config.substeps),
      load_(config.load),
      hands_(config.hands) {
  if (config.legs.empty()) fail("legs: expected one leg per actuator of the model, got none");
  if (config.legs.size() > static_cast<std::size_t>(kMaxManipulators)) {
    fail("legs: expected at most " + std::to_string(kMaxManipulators) + " legs, got " +
         std::to_string(config.legs.size()));
  }
  for (std::size_t i = 0; i < config.legs.size(); ++i) check_leg(config.legs[i], i);
  map_legs(config);
  find_platform();
  find_connects();
  check_hands();
  mjModel* m = model_.get();
  for (const Leg& leg : legs_) {
    m->dof_damping[leg.dof] = leg.params.viscous_friction_Ns_per_m;
    m->dof_frictionloss[leg.dof] = leg.params.friction_loss_N;
    m->dof_armature[leg.dof] = leg.params.armature_kg;
  }
  mj_setConst(m, data_.get());  // the armature changes the constants at qpos0
  reset();
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_CONNECT) continue;
    const double gap = mujoco_detail::connect_gap(m, data_.get(), e);
    if (!(gap <= kAssemblyTolerance_m)) {
      fail("model_path: " + model_path_ + ": connect " + name_of(m, mjOBJ_EQUALITY, e) +
           " is open by " + format_number(gap * 1e9) +
           " nm at qpos0 (the model must be assembled there, within 1 nm)");
    }
  }
  centre0_z_m_ = data_->site_xpos[3 * centre_site_ + 2];
  mju_copy(platform0_mat_, data_->xmat + 9 * platform_body_, 9);
}

MujocoPlatformPlant::~MujocoPlatformPlant() = default;
MujocoPlatformPlant::MujocoPlatformPlant(MujocoPlatformPlant&&) noexcept = default;
MujocoPlatformPlant& MujocoPlatformPlant::operator=(MujocoPlatformPlant&&) noexcept = default;

void MujocoPlatformPlant::map_legs(const MujocoPlatformConfig& config) {
  const mjModel* m = model_.get();
  const std::size_t n = config.legs.size();
  if (static_cast<std::size_t>(m->nu) != n) {
    fail("legs: " + model_path_ + " has " + std::to_string(m->nu) +
         " legs (its actuators: " + mujoco_detail::actuator_names(m) + "), " + std::to_string(n) +
         " legs were given (one per actuator)");
  }
  if (n != kLegs) {
    fail("legs: expected the 3 legs of a three-legged platform, got " + std::to_string(n));
  }
  legs_.assign(n, Leg{});
  for (std::size_t i = 0; i < n; ++i) {
    const MujocoLeg& leg = config.legs[i];
    const std::string field = leg_field(i, "actuator");
    const int a = mujoco_detail::find_actuator(m, leg.actuator, field, model_path_);
    for (std::size_t other = 0; other < i; ++other) {
      if (config.legs[other].actuator == leg.actuator) {
        fail(field + ": \"" + leg.actuator + "\" is named twice (also legs[" +
             std::to_string(other) + "])");
      }
    }
    if (m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_gear[6 * a] != 1.0) {
      fail(field + ": \"" + leg.actuator + "\" in " + model_path_ +
           " must drive a joint with gear 1 (force in N)");
    }
    const int j = m->actuator_trnid[2 * a];
    if (m->jnt_type[j] != mjJNT_SLIDE) {
      fail(field + ": \"" + leg.actuator + "\" drives joint " + name_of(m, mjOBJ_JOINT, j) +
           ", which is not a slide: a leg must be a slide joint (prismatic)");
    }
    legs_[i] = Leg{leg, a, m->jnt_bodyid[j], m->jnt_qposadr[j], m->jnt_dofadr[j]};
  }
}

void MujocoPlatformPlant::find_platform() {
  const mjModel* m = model_.get();
  const std::string model = "model_path: " + model_path_ + ": ";
  platform_body_ = mj_name2id(m, mjOBJ_BODY, "platform");
  if (platform_body_ < 0) fail(model + "the model has no body named platform");
  centre_site_ = mj_name2id(m, mjOBJ_SITE, "platform_centre");
  if (centre_site_ < 0 || m->site_bodyid[centre_site_] != platform_body_) {
    fail(model + "the model has no site platform_centre on body platform");
  }
  const mjtNum* ipos = m->body_ipos + 3 * platform_body_;
  const mjtNum* spos = m->site_pos + 3 * centre_site_;
  if (std::hypot(ipos[0] - spos[0], ipos[1] - spos[1], ipos[2] - spos[2]) > kAssemblyTolerance_m) {
    fail(model + "site platform_centre must be at the platform's centre of mass");
  }
}

// Each leg's spherical joint: the one active connect between the body its
// slide moves and the platform.
void MujocoPlatformPlant::find_connects() {
  const mjModel* m = model_.get();
  for (std::size_t i = 0; i < legs_.size(); ++i) {
    Leg& leg = legs_[i];
    int found = 0;
    for (int e = 0; e < m->neq; ++e) {
      if (m->eq_type[e] != mjEQ_CONNECT || m->eq_active[e] == 0) continue;
      const int b1 = m->eq_obj1id[e], b2 = m->eq_obj2id[e];
      if (!((b1 == leg.body && b2 == platform_body_) || (b2 == leg.body && b1 == platform_body_))) {
        continue;
      }
      ++found;
      leg.connect = e;
      leg.platform_side = b2 == platform_body_ ? 1 : 0;
    }
    if (found != 1) {
      fail("model_path: " + model_path_ + ": expected one active connect between body " +
           name_of(m, mjOBJ_BODY, leg.body) + " (moved by legs[" + std::to_string(i) +
           "]'s slide) and platform, found " + std::to_string(found));
    }
  }
}

void MujocoPlatformPlant::check_hands() const {
  for (std::size_t k = 0; k < hands_.size(); ++k) {
    const HandForce& h = hands_[k];
    const std::string field = "hands[" + std::to_string(k) + "]";
    if (h.on < 0 || static_cast<std::size_t>(h.on) >= legs_.size()) {
      fail(field + ".on: expected a leg index < " + std::to_string(legs_.size()) +
           " (-1, a hand on the load: the platform's load is config.load), got " +
           std::to_string(h.on));
    }
    if (!(h.from_s >= 0.0 && h.to_s > h.from_s)) {
      fail(field + ": expected 0 <= from_s < to_s, got from_s = " + format_number(h.from_s) +
           ", to_s = " + format_number(h.to_s));
    }
  }
}

void MujocoPlatformPlant::reset() noexcept {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  braking_ = {};
  for (const Leg& leg : legs_) m->dof_damping[leg.dof] = leg.params.viscous_friction_Ns_per_m;
  diverged_ = 0;
  mj_resetData(m, d);
  mj_forward(m, d);
}

double MujocoPlatformPlant::hand_force(std::size_t i, double t_s) const noexcept {
  return hand_force_on(hands_, static_cast<int>(i), t_s);
}

void MujocoPlatformPlant::apply_loads(double t_s) noexcept {
  mjData* d = data_.get();
  for (std::size_t i = 0; i < legs_.size(); ++i) d->qfrc_applied[legs_[i].dof] = hand_force(i, t_s);
  mjtNum* w = d->xfrc_applied + 6 * platform_body_;
  w[2] = evaluate(load_.force_z_N, t_s).value;
  w[3] = evaluate(load_.torque_x_Nm, t_s).value;
  w[4] = evaluate(load_.torque_y_Nm, t_s).value;
}

void MujocoPlatformPlant::advance(double t_s, const double* currents_A) noexcept {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (std::size_t i = 0; i < legs_.size(); ++i) {
    const double current = std::isfinite(currents_A[i]) ? currents_A[i] : 0.0;
    d->ctrl[legs_[i].actuator] = legs_[i].params.force_constant_N_per_A * current;
  }
  const int resets_before = mujoco_detail::divergence_resets(d);
  const double h = period_s_ / static_cast<double>(substeps_);
  for (int s = 0; s < substeps_; ++s) {
    apply_loads(t_s + static_cast<double>(s) * h);
    mj_step(m, d);
  }
  if (mujoco_detail::divergence_resets(d) != resets_before) ++diverged_;
  // After mj_step the positions belong to RK4's last stage: recompute them
  // from the integrated qpos (this changes no trajectory, see mujoco_plant).
  mj_kinematics(m, d);
}

void MujocoPlatformPlant::set_braking(std::size_t i, bool on) noexcept {
  if (i >= legs_.size()) return;
  braking_[i] = on;
  const MujocoLeg& p = legs_[i].params;
  model_->dof_damping[legs_[i].dof] =
      p.viscous_friction_Ns_per_m + (on ? p.brake_damping_Ns_per_m : 0.0);
}

double MujocoPlatformPlant::measured_position(std::size_t i) const noexcept {
  const double x = data_->qpos[legs_[i].qpos];
  const double res = legs_[i].params.encoder_resolution_m;
  return res <= 0.0 ? x : res * std::round(x / res);
}

PlantTruthSample MujocoPlatformPlant::truth(std::size_t i, double t_s) const noexcept {
  PlantTruthSample s;
  s.x_m = data_->qpos[legs_[i].qpos];
  s.v_m_s = data_->qvel[legs_[i].dof];
  s.f_hand_N = hand_force(i, t_s);
  s.f_ext_N = s.f_hand_N;
  if (!load_.empty()) {
    const std::array<double, 3> f =
        load_shares(evaluate(load_.force_z_N, t_s).value, evaluate(load_.torque_x_Nm, t_s).value,
                    evaluate(load_.torque_y_Nm, t_s).value);
    s.f_ext_N += f[i];
  }
  return s;
}

PlatformPose MujocoPlatformPlant::platform_pose() const noexcept {
  const mjtNum* r = data_->xmat + 9 * platform_body_;
  // The platform-fixed direction that was world +z at qpos0 (R0ᵀ e_z), now.
  const mjtNum* up0 = platform0_mat_ + 6;
  mjtNum n[3];
  mju_mulMatVec(n, r, up0, 3, 3);
  return {data_->site_xpos[3 * centre_site_ + 2] - centre0_z_m_,
          std::atan2(-n[1], std::hypot(n[0], n[2])), std::atan2(n[0], n[2])};
}

double MujocoPlatformPlant::loop_closure_violation_m() const noexcept {
  const mjModel* m = model_.get();
  double worst = 0.0;
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] == mjEQ_CONNECT) {
      worst = std::max(worst, mujoco_detail::connect_gap(m, data_.get(), e));
    }
  }
  return worst;
}

// Leg i's attachment point on the platform, world coordinates.
void MujocoPlatformPlant::attachment(std::size_t i, double out[3]) const noexcept {
  const Leg& leg = legs_[i];
  const mjtNum* anchor = model_->eq_data + mjNEQDATA * leg.connect + 3 * leg.platform_side;
  mju_rotVecMat(out, anchor, data_->xmat + 9 * platform_body_);
  mju_addTo3(out, data_->xpos + 3 * platform_body_);
}

// Mᵀ: column i is (1, y_i, −x_i), leg i's attachment point relative to the
// centre at the pose now; false where the points are collinear.
bool MujocoPlatformPlant::plane_transpose(Eigen::Matrix3d& mt) const noexcept {
  const mjtNum* c = data_->site_xpos + 3 * centre_site_;
  for (std::size_t i = 0; i < kLegs; ++i) {
    double p[3];
    attachment(i, p);
    const auto col = static_cast<Eigen::Index>(i);
    mt(0, col) = 1.0;
    mt(1, col) = p[1] - c[1];
    mt(2, col) = -(p[0] - c[0]);
  }
  const double det = mt.determinant();
  return std::isfinite(det) && det != 0.0;
}

std::array<double, 3> MujocoPlatformPlant::load_shares(double f_z_N, double tau_x_Nm,
                                                       double tau_y_Nm) const noexcept {
  // Mᵀ f = w with M's rows (1, y_i, −x_i): Σ f_i = f_z, Σ y_i f_i = τ_x,
  // −Σ x_i f_i = τ_y (the moments of vertical forces at (x_i, y_i)).
  Eigen::Matrix3d mt;
  if (!plane_transpose(mt)) return {0.0, 0.0, 0.0};
  const Eigen::Vector3d f = mt.inverse() * Eigen::Vector3d(f_z_N, tau_x_Nm, tau_y_Nm);
  return {f(0), f(1), f(2)};
}

std::array<double, 9> MujocoPlatformPlant::pose_from_extensions() const noexcept {
  // M p = x (z_i = z + roll·y_i − pitch·x_i = x_i): p = M⁻¹ x.
  Eigen::Matrix3d mt;
  if (!plane_transpose(mt)) return {};
  const Eigen::Matrix3d a = mt.transpose().inverse();
  std::array<double, 9> out{};
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index k = 0; k < 3; ++k) out[static_cast<std::size_t>(3 * r + k)] = a(r, k);
  }
  return out;
}

}  // namespace teleop::control
