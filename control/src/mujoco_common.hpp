// What the MuJoCo plants (mujoco_plant.cpp, mujoco_platform.cpp) share:
// loading a model with one-line errors, finding an actuator, the period
// check, a connect's gap and MuJoCo's divergence count. Internal to
// teleop_mujoco.
#pragma once

#include <string>
#include <string_view>

#include <mujoco/mujoco.h>

namespace teleop::control::mujoco_detail {

// How closely period_s must equal substeps × timestep (relative).
inline constexpr double kPeriodTolerance = 1e-9;

// Throws MujocoPlantError(message).
[[noreturn]] void fail(const std::string& message);

// MuJoCo's multi-line messages on one line: lines trimmed, empty ones
// dropped, the rest joined by "; ".
std::string one_line(std::string_view text);

// The model's actuator names, ", "-separated ("none" without any).
std::string actuator_names(const mjModel* m);

// The model at `path` (the caller owns it), or a MujocoPlantError on the
// field model_path: an empty path, a missing file, MuJoCo's parser message.
mjModel* load(const std::string& path);

// The id of the actuator `name`, or a MujocoPlantError on `field`
// ("<field>: "<name>" is not an actuator of <model_path> (it has …)").
int find_actuator(const mjModel* m, const std::string& name, const std::string& field,
                  const std::string& model_path);

// A MujocoPlantError on substeps (< 1) or period_s (not substeps × timestep).
void check_period(double period_s, int substeps, double timestep, const std::string& model_path);

// |anchor in body1 − anchor in body2| of connect equality `eq`, in world
// coordinates (m). eq_data holds the anchor in body1's frame (0–2) and in
// body2's frame (3–5), the latter fixed by MuJoCo from the pose at qpos0.
double connect_gap(const mjModel* m, const mjData* d, int eq) noexcept;

// How often MuJoCo has reset the data for a bad qpos, qvel or qacc.
int divergence_resets(const mjData* d) noexcept;

}  // namespace teleop::control::mujoco_detail
