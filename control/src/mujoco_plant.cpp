#include "teleop/control/mujoco_plant.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include <mujoco/mujoco.h>

#include "mujoco_common.hpp"
#include "teleop/control/text.hpp"

namespace teleop::control {
namespace {

// How closely the model at qpos0 must match pose() of its own motor angles.
constexpr double kAssemblyTolerance_m = 1e-9;
constexpr double kAssemblyTolerance_rad = 1e-9;
using control::format_number;
using mujoco_detail::fail;

std::string point_mm(double x_m, double y_m) {
  return "(" + format_number(x_m * 1e3) + ", " + format_number(y_m * 1e3) + ") mm";
}

// The qpos address of a hinge joint named `name`, or a MujocoPlantError.
int hinge_qpos(const mjModel* m, const std::string& path, const char* name) {
  const int j = mj_name2id(m, mjOBJ_JOINT, name);
  if (j < 0) fail(path + ": the model has no joint named " + std::string(name));
  if (m->jnt_type[j] != mjJNT_HINGE) {
    fail(path + ": joint " + std::string(name) + " must be a hinge");
  }
  return m->jnt_qposadr[j];
}

int qpos_of(const mjModel* m, const char* joint) {
  return m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, joint)];
}

}  // namespace

MujocoPlant::MujocoPlant(const MujocoPlantConfig& config)
    : MujocoSimulation(config.model_path, config.period_s, config.substeps),
      geometry_(config.geometry) {
  try {
    validate(geometry_);
  } catch (const std::invalid_argument& e) {
    fail(std::string("geometry.") + e.what());
  }
  map_actuators(config);
  find_contract_ids();
  start_qpos_.assign(model_->qpos0, model_->qpos0 + model_->nq);
  reset();
  check_assembly();
}

MujocoPlant::~MujocoPlant() = default;
MujocoPlant::MujocoPlant(MujocoPlant&&) noexcept = default;
MujocoPlant& MujocoPlant::operator=(MujocoPlant&&) noexcept = default;

void MujocoPlant::map_actuators(const MujocoPlantConfig& config) {
  const mjModel* m = model_.get();
  const std::size_t n = config.actuators.size();
  if (n == 0) fail("actuators: expected at least one actuator binding, got none");
  bindings_.assign(n, Binding{});
  for (std::size_t k = 0; k < n; ++k) {
    const MujocoActuatorBinding& b = config.actuators[k];
    const std::string field = "actuators[" + std::to_string(k) + "]";
    const int a = mujoco_detail::find_actuator(m, b.actuator, field + ".actuator", model_path_);
    if (b.manipulator >= n) {
      fail(field + ".manipulator: expected an index < " + std::to_string(n) +
           " (one per binding), got " + std::to_string(b.manipulator));
    }
    for (std::size_t other = 0; other < k; ++other) {
      const std::string also = " (also actuators[" + std::to_string(other) + "])";
      if (config.actuators[other].actuator == b.actuator) {
        fail(field + ".actuator: \"" + b.actuator + "\" is mapped twice" + also);
      }
      if (config.actuators[other].manipulator == b.manipulator) {
        fail(field + ".manipulator: " + std::to_string(b.manipulator) + " is mapped twice" + also);
      }
    }
    if (m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_gear[6 * a] != 1.0) {
      fail(field + ".actuator: \"" + b.actuator + "\" in " + model_path_ +
           " must drive a joint with gear 1 (torque in N·m)");
    }
    const int j = m->actuator_trnid[2 * a];
    bindings_[b.manipulator] = Binding{a, j, m->jnt_qposadr[j], m->jnt_dofadr[j]};
  }
}

void MujocoPlant::find_contract_ids() {
  const mjModel* m = model_.get();
  qpos_theta1_ = hinge_qpos(m, model_path_, "theta1");
  qpos_psi2_ = hinge_qpos(m, model_path_, "psi2");
  qpos_theta5_ = hinge_qpos(m, model_path_, "theta5");
  qpos_psi3_ = hinge_qpos(m, model_path_, "psi3");
  dof_theta1_ = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "theta1")];
  dof_theta5_ = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "theta5")];
  tip_site_ = mj_name2id(m, mjOBJ_SITE, "tip");
  if (tip_site_ < 0) fail(model_path_ + ": the model has no site named tip");
  tip_body_ = m->site_bodyid[tip_site_];
  const mjtNum* ipos = m->body_ipos + 3 * tip_body_;
  const mjtNum* spos = m->site_pos + 3 * tip_site_;
  if (std::hypot(ipos[0] - spos[0], ipos[1] - spos[1], ipos[2] - spos[2]) > kAssemblyTolerance_m) {
    fail(model_path_ + ": the body of site tip must have its centre of mass on the site");
  }
  loop_eq_ = mj_name2id(m, mjOBJ_EQUALITY, "loop");
  if (loop_eq_ < 0 || m->eq_type[loop_eq_] != mjEQ_CONNECT) {
    fail(model_path_ + ": the model has no connect equality named loop");
  }
}

// At qpos0 the joints sit where pose() puts P1, P5, P2, P3, P4 for the
// model's own θ1, θ5, and ψ2, ψ3 are pose()'s: the XML and the kinematics
// describe one mechanism in one set of angles.
void MujocoPlant::check_assembly() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  const PantographAngles q{m->qpos0[qpos_theta1_], m->qpos0[qpos_theta5_]};
  const std::optional<PantographPose> p = pose(geometry_, q);
  if (!p) fail(model_path_ + ": the loop cannot close at qpos0 for the configured geometry");
  const double a5 = geometry_.a5_m;
  const struct {
    const char* joint;
    PlanarPoint expected;
  } anchors[] = {
      {"theta1", {-a5 / 2, 0.0}}, {"psi2", p->p5}, {"theta5", {a5 / 2, 0.0}}, {"psi3", p->p3}};
  for (const auto& a : anchors) {
    const mjtNum* x = d->xanchor + 3 * mj_name2id(m, mjOBJ_JOINT, a.joint);
    if (std::hypot(x[0] - a.expected.x_m, x[1] - a.expected.y_m, x[2]) > kAssemblyTolerance_m) {
      fail(model_path_ + ": joint " + a.joint + " is at " + point_mm(x[0], x[1]) +
           " at qpos0, the geometry puts it at " + point_mm(a.expected.x_m, a.expected.y_m));
    }
  }
  const PlanarPoint t = tip();
  if (std::hypot(t.x_m - p->p4.x_m, t.y_m - p->p4.y_m) > kAssemblyTolerance_m) {
    fail(model_path_ + ": site tip is at " + point_mm(t.x_m, t.y_m) +
         " at qpos0, the geometry puts P4 at " + point_mm(p->p4.x_m, p->p4.y_m));
  }
  if (std::abs(m->qpos0[qpos_psi2_] - p->psi2_rad) > kAssemblyTolerance_rad ||
      std::abs(m->qpos0[qpos_psi3_] - p->psi3_rad) > kAssemblyTolerance_rad) {
    fail(model_path_ + ": psi2, psi3 at qpos0 are not the passive angles of pose() (" +
         format_number(p->psi2_rad) + ", " + format_number(p->psi3_rad) + " rad)");
  }
}

void MujocoPlant::set_start(const PantographAngles& motor_angles) {
  const std::optional<PantographPose> p = pose(geometry_, motor_angles);
  if (!p) {
    fail("start: the loop cannot close at theta1 = " + format_number(motor_angles.theta1_rad) +
         " rad, theta5 = " + format_number(motor_angles.theta5_rad) +
         " rad (pose() finds no assembly for the geometry)");
  }
  start_qpos_[qpos_theta1_] = motor_angles.theta1_rad;
  start_qpos_[qpos_psi2_] = p->psi2_rad;
  start_qpos_[qpos_theta5_] = motor_angles.theta5_rad;
  start_qpos_[qpos_psi3_] = p->psi3_rad;
  reset();
}

void MujocoPlant::reset() noexcept {
  mjData* d = data_.get();
  mj_resetData(model_.get(), d);
  for (std::size_t k = 0; k < start_qpos_.size(); ++k) d->qpos[k] = start_qpos_[k];
  tip_force_N_[0] = tip_force_N_[1] = 0.0;
  mj_forward(model_.get(), d);
  update_positions();
}

PantographAngles MujocoPlant::motor_angles() const noexcept {
  return {data_->qpos[qpos_theta1_], data_->qpos[qpos_theta5_]};
}

std::optional<TipState> MujocoPlant::tip_state() const noexcept {
  const mjData* d = data_.get();
  return pantograph_tip_state(geometry_, motor_angles(),
                              {d->qvel[dof_theta1_], d->qvel[dof_theta5_]});
}

// The constant tip force plus the loads at t_s on the state now (a tip
// whose Jacobian is undefined feels the constant force only).
void MujocoPlant::apply_tip_force(double t_s) noexcept {
  double fx = tip_force_N_[0];
  double fy = tip_force_N_[1];
  if (!loads_.empty()) {
    if (const std::optional<TipState> s = tip_state()) {
      const PlanarForce f = tip_forces(loads_, t_s, *s).total();
      fx += f.x_N;
      fy += f.y_N;
    }
  }
  mjtNum* f = data_->xfrc_applied + 6 * tip_body_;
  f[0] = fx;
  f[1] = fy;
  if (hands_.empty()) return;
  for (std::size_t i = 0; i < bindings_.size(); ++i) {
    data_->qfrc_applied[bindings_[i].dof] = joint_hand_Nm(i, t_s);
  }
}

void MujocoPlant::set_joint_hands(std::vector<HandForce> hands) {
  for (std::size_t k = 0; k < hands.size(); ++k) {
    const int on = hands[k].on;
    if (on < 0 || static_cast<std::size_t>(on) >= bindings_.size()) {
      fail("hands[" + std::to_string(k) + "].on: expected a manipulator index < " +
           std::to_string(bindings_.size()) + ", got " + std::to_string(on));
    }
  }
  hands_ = std::move(hands);
}

double MujocoPlant::joint_hand_Nm(std::size_t i, double t_s) const noexcept {
  return hand_force_on(hands_, static_cast<int>(i), t_s);
}

MujocoStepStatus MujocoPlant::advance(const double* torques_Nm, double t_s) noexcept {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  MujocoStepStatus status = MujocoStepStatus::ok;
  for (std::size_t i = 0; i < bindings_.size(); ++i) {
    double tau = torques_Nm[i];
    if (!std::isfinite(tau)) {
      tau = 0.0;
      status = MujocoStepStatus::non_finite_torque;
    }
    d->ctrl[bindings_[i].actuator] = tau;
  }
  const int resets_before = mujoco_detail::divergence_resets(d);
  const double h = period_s_ / static_cast<double>(substeps_);
  for (int s = 0; s < substeps_; ++s) {
    apply_tip_force(t_s + static_cast<double>(s) * h);
    mj_step(m, d);
  }
  if (mujoco_detail::divergence_resets(d) != resets_before) status = MujocoStepStatus::diverged;
  update_positions();
  return status;
}

// After mj_step, MuJoCo's positions belong to the last RK4 stage, not to
// the integrated qpos; recomputing the kinematics makes tip() and the loop
// closure describe the state that joint_angle_rad() reads. The next mj_step
// recomputes everything from qpos and qvel, so this changes no trajectory.
void MujocoPlant::update_positions() noexcept { mj_kinematics(model_.get(), data_.get()); }

void MujocoPlant::set_tip_force(double fx_N, double fy_N) noexcept {
  tip_force_N_[0] = std::isfinite(fx_N) ? fx_N : 0.0;
  tip_force_N_[1] = std::isfinite(fy_N) ? fy_N : 0.0;
}

const MujocoPlant::Binding& MujocoPlant::binding(std::size_t i, const char* field) const {
  if (i >= bindings_.size()) {
    fail(std::string(field) + ": expected a manipulator index < " +
         std::to_string(bindings_.size()) + ", got " + std::to_string(i));
  }
  return bindings_[i];
}

namespace {
// The field's name is built only for the message: a valid value allocates
// nothing (MujocoJointPlant::set_braking changes the damping mid-run).
void require_non_negative(double value, const char* field, std::size_t i) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    fail(std::string(field) + "[" + std::to_string(i) + "]: expected a finite number ≥ 0, got " +
         format_number(value));
  }
}
}  // namespace

void MujocoPlant::set_joint_damping(std::size_t i, double damping_Nms_per_rad) {
  const Binding& b = binding(i, "joint_damping");
  require_non_negative(damping_Nms_per_rad, "joint_damping", i);
  model_->dof_damping[b.dof] = damping_Nms_per_rad;
}

void MujocoPlant::set_joint_friction_loss(std::size_t i, double friction_Nm) {
  const Binding& b = binding(i, "joint_friction_loss");
  require_non_negative(friction_Nm, "joint_friction_loss", i);
  model_->dof_frictionloss[b.dof] = friction_Nm;
}

void MujocoPlant::set_armature(std::size_t i, double armature_kg_m2) {
  const Binding& b = binding(i, "armature");
  require_non_negative(armature_kg_m2, "armature", i);
  model_->dof_armature[b.dof] = armature_kg_m2;
  mj_setConst(model_.get(), data_.get());
  reset();
}

double MujocoPlant::joint_angle_rad(std::size_t i) const noexcept {
  return i < bindings_.size() ? data_->qpos[bindings_[i].qpos] : 0.0;
}

double MujocoPlant::joint_velocity_rad_s(std::size_t i) const noexcept {
  return i < bindings_.size() ? data_->qvel[bindings_[i].dof] : 0.0;
}

PlanarPoint MujocoPlant::tip() const noexcept {
  const mjtNum* x = data_->site_xpos + 3 * tip_site_;
  return {x[0], x[1]};
}

double MujocoPlant::loop_closure_violation_m() const noexcept {
  return mujoco_detail::connect_gap(model_.get(), data_.get(), loop_eq_);
}

// ---------------------------------------------------------------- MujocoJointPlant

namespace {

void require_joint(bool ok, std::size_t i, const char* key, double value) {
  if (!ok) {
    fail("joints[" + std::to_string(i) + "]." + key + ": expected a finite number" +
         (std::string_view(key) == "initial_angle_rad" ? "" : " ≥ 0") + ", got " +
         format_number(value));
  }
}

void check_joint(const MujocoJoint& j, std::size_t i, std::size_t mechanisms) {
  const auto fine = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const std::pair<const char*, double> non_negative[] = {
      {"torque_constant_Nm_per_A", j.torque_constant_Nm_per_A},
      {"damping_Nms_per_rad", j.damping_Nms_per_rad},
      {"friction_loss_Nm", j.friction_loss_Nm},
      {"armature_kg_m2", j.armature_kg_m2},
      {"brake_damping_Nms_per_rad", j.brake_damping_Nms_per_rad},
      {"encoder_resolution_rad", j.encoder_resolution_rad}};
  for (const auto& [key, value] : non_negative) require_joint(fine(value), i, key, value);
  require_joint(std::isfinite(j.initial_angle_rad), i, "initial_angle_rad", j.initial_angle_rad);
  if (j.mechanism >= mechanisms) {
    fail("joints[" + std::to_string(i) + "].mechanism: expected an index < " +
         std::to_string(mechanisms) + ", got " + std::to_string(j.mechanism));
  }
}

// `actuators[l]` of mechanism k's plant in `text` as `joints[globals[l]]`.
std::string global_indices(std::string text, const std::vector<std::size_t>& globals) {
  constexpr std::string_view kList = "actuators[";
  for (std::size_t at = text.find(kList); at != std::string::npos; at = text.find(kList, at)) {
    const std::size_t close = text.find(']', at);
    const std::string index = text.substr(at + kList.size(), close - at - kList.size());
    const std::size_t local = index.empty() ? globals.size() : std::stoul(index);
    if (close == std::string::npos || local >= globals.size()) break;
    const std::string global = "joints[" + std::to_string(globals[local]) + "]";
    text.replace(at, close + 1 - at, global);
    at += global.size();
  }
  return text;
}

// A MujocoPlant message in the joint plant's fields: `actuators[l]` is the
// mechanism's l-th joint, the period is the plant's own, and the rest is
// about the mechanism's model.
[[noreturn]] void rethrow_for(const MujocoPlantError& e, std::size_t k,
                              const std::vector<std::size_t>& globals) {
  const std::string what = e.what();
  if (what.rfind("actuators[", 0) == 0) fail(global_indices(what, globals));
  if (what.rfind("period_s:", 0) == 0 || what.rfind("substeps:", 0) == 0) fail(what);
  const std::string field = "mechanisms[" + std::to_string(k) + "].model_path: ";
  constexpr std::string_view kModel = "model_path: ";
  fail(field + (what.rfind(kModel, 0) == 0 ? what.substr(kModel.size()) : what));
}

// Motor 1 or 2 of the pantograph, from the joint the actuator drives.
bool motor_is_theta5(const mjModel* m, const MujocoJoint& j, std::size_t i) {
  const int a = mj_name2id(m, mjOBJ_ACTUATOR, j.actuator.c_str());
  const char* joint = mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * a]);
  const std::string_view name = joint != nullptr ? joint : "";
  if (name != "theta1" && name != "theta5") {
    fail("joints[" + std::to_string(i) + "].actuator: \"" + j.actuator +
         "\" must drive a motor joint (theta1 or theta5), it drives " + std::string(name));
  }
  return name == "theta5";
}

}  // namespace

MujocoJointPlant::MujocoJointPlant(const MujocoJointPlantConfig& config)
    : joints_(config.joints), lanes_(config.joints.size()) {
  const std::size_t n_mech = config.mechanisms.size();
  if (n_mech == 0) fail("mechanisms: expected at least one mechanism, got none");
  if (joints_.size() > static_cast<std::size_t>(kMaxManipulators)) {
    fail("joints: expected at most " + std::to_string(kMaxManipulators) + " joints, got " +
         std::to_string(joints_.size()));
  }
  for (std::size_t i = 0; i < joints_.size(); ++i) check_joint(joints_[i], i, n_mech);
  for (std::size_t k = 0; k < config.hands.size(); ++k) {
    const int on = config.hands[k].on;
    if (on < 0 || static_cast<std::size_t>(on) >= joints_.size()) {
      fail("hands[" + std::to_string(k) + "].on: expected a joint index < " +
           std::to_string(joints_.size()) + " (a hand on a load: the plant has none), got " +
           std::to_string(on));
    }
  }
  plants_.reserve(n_mech);
  for (std::size_t k = 0; k < n_mech; ++k) add_mechanism(config, k);
}

void MujocoJointPlant::add_mechanism(const MujocoJointPlantConfig& config, std::size_t k) {
  const MujocoMechanism& mech = config.mechanisms[k];
  MujocoPlantConfig c{mech.model_path, {}, config.period_s, config.substeps, mech.geometry};
  std::vector<std::size_t> globals;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].mechanism != k) continue;
    lanes_[i] = {k, globals.size(), false};
    c.actuators.push_back({joints_[i].actuator, globals.size()});
    globals.push_back(i);
  }
  if (globals.empty()) {
    fail("mechanisms[" + std::to_string(k) + "]: no joint drives mechanism \"" + mech.name + "\"");
  }
  try {
    plants_.emplace_back(c);
  } catch (const MujocoPlantError& e) {
    rethrow_for(e, k, globals);
  }
  MujocoPlant& plant = plants_.back();
  const mjModel* m = plant.model();
  // Every actuator of the model drives a manipulator: one left out would
  // leave its motor passive behind the scenario's back.
  for (int a = 0; a < m->nu; ++a) {
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
    const std::string_view actuator = name != nullptr ? name : "";
    if (std::none_of(c.actuators.begin(), c.actuators.end(),
                     [&](const MujocoActuatorBinding& b) { return b.actuator == actuator; })) {
      fail("mechanisms[" + std::to_string(k) + "]: actuator \"" + std::string(actuator) + "\" of " +
           mech.model_path + " drives no joint (each of the model's actuators needs one)");
    }
  }
  PantographAngles start{m->qpos0[qpos_of(m, "theta1")], m->qpos0[qpos_of(m, "theta5")]};
  for (std::size_t l = 0; l < globals.size(); ++l) {
    const std::size_t i = globals[l];
    const MujocoJoint& j = joints_[i];
    plant.set_joint_damping(l, j.damping_Nms_per_rad);
    plant.set_joint_friction_loss(l, j.friction_loss_Nm);
    plant.set_armature(l, j.armature_kg_m2);
    lanes_[i].theta5 = motor_is_theta5(m, j, i);
    (lanes_[i].theta5 ? start.theta5_rad : start.theta1_rad) = j.initial_angle_rad;
  }
  try {
    plant.set_start(start);
  } catch (const MujocoPlantError& e) {
    fail("joints[" + std::to_string(globals.front()) + "].initial_angle_rad: " +
         std::string(e.what()).substr(std::string_view("start: ").size()));
  }
  plant.set_tip_loads(mech.loads);
  std::vector<HandForce> hands;
  for (const HandForce& h : config.hands) {
    const auto at = std::find(globals.begin(), globals.end(), static_cast<std::size_t>(h.on));
    if (h.on >= 0 && at != globals.end()) {
      hands.push_back({static_cast<int>(at - globals.begin()), h.force, h.from_s, h.to_s});
    }
  }
  plant.set_joint_hands(std::move(hands));
  torques_Nm_.emplace_back(globals.size(), 0.0);
}

double MujocoJointPlant::measured_position(std::size_t i) const noexcept {
  const Lane& l = lanes_[i];
  const double x = plants_[l.mechanism].joint_angle_rad(l.local);
  const double res = joints_[i].encoder_resolution_rad;
  return res <= 0.0 ? x : res * std::round(x / res);
}

TipForces MujocoJointPlant::tip_forces_at(std::size_t k, double t_s) const noexcept {
  const MujocoPlant& plant = plants_[k];
  if (plant.tip_loads().empty()) return {};
  const std::optional<TipState> s = plant.tip_state();
  return s ? tip_forces(plant.tip_loads(), t_s, *s) : TipForces{};
}

PlantTruthSample MujocoJointPlant::truth(std::size_t i, double t_s) const noexcept {
  const Lane& l = lanes_[i];
  const MujocoPlant& plant = plants_[l.mechanism];
  PlantTruthSample s;
  s.x_m = plant.joint_angle_rad(l.local);
  s.v_m_s = plant.joint_velocity_rad_s(l.local);
  s.f_hand_N = plant.joint_hand_Nm(l.local, t_s);
  s.f_ext_N = s.f_hand_N;
  if (!plant.tip_loads().empty()) {
    const std::array<double, 2> tau = pantograph_joint_torques(
        plant.geometry(), plant.motor_angles(), tip_forces_at(l.mechanism, t_s).total());
    s.f_ext_N += tau[l.theta5 ? 1 : 0];
  }
  return s;
}

void MujocoJointPlant::advance(double t_s, const double* currents_A) noexcept {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const double current = std::isfinite(currents_A[i]) ? currents_A[i] : 0.0;
    torques_Nm_[lanes_[i].mechanism][lanes_[i].local] =
        joints_[i].torque_constant_Nm_per_A * current;
  }
  for (std::size_t k = 0; k < plants_.size(); ++k) {
    if (plants_[k].advance(torques_Nm_[k].data(), t_s) == MujocoStepStatus::diverged) ++diverged_;
  }
}

// The damping is validated at construction: set_joint_damping cannot throw here.
void MujocoJointPlant::set_braking(std::size_t i, bool on) noexcept {
  if (i >= joints_.size() || braking_[i] == on) return;
  braking_[i] = on;
  const MujocoJoint& j = joints_[i];
  plants_[lanes_[i].mechanism].set_joint_damping(
      lanes_[i].local, j.damping_Nms_per_rad + (on ? j.brake_damping_Nms_per_rad : 0.0));
}

}  // namespace teleop::control
