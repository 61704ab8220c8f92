#include "mujoco_common.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "teleop/control/mujoco_types.hpp"
#include "teleop/control/text.hpp"

namespace teleop::control::mujoco_detail {
namespace {
constexpr int kErrorSize = 1024;
}  // namespace

void fail(const std::string& message) { throw MujocoPlantError(message); }

std::string one_line(std::string_view text) {
  std::string out;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
    while (!line.empty() && line.front() == ' ') line.remove_prefix(1);
    if (line.empty()) continue;
    if (!out.empty()) out += "; ";
    out += line;
  }
  return out;
}

std::string actuator_names(const mjModel* m) {
  std::string names;
  for (int a = 0; a < m->nu; ++a) {
    if (!names.empty()) names += ", ";
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
    names += name != nullptr ? name : "(unnamed)";
  }
  return names.empty() ? "none" : names;
}

mjModel* load(const std::string& path) {
  std::error_code ec;
  if (path.empty()) fail("model_path: expected the path of an MJCF file, got an empty string");
  if (!std::filesystem::is_regular_file(path, ec)) fail("model_path: no such file: " + path);
  std::array<char, kErrorSize> error{};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
  if (m == nullptr) {
    fail("model_path: MuJoCo cannot load " + path + ": " + one_line(error.data()));
  }
  return m;
}

int find_actuator(const mjModel* m, const std::string& name, const std::string& field,
                  const std::string& model_path) {
  const int a = mj_name2id(m, mjOBJ_ACTUATOR, name.c_str());
  if (a < 0) {
    fail(field + ": \"" + name + "\" is not an actuator of " + model_path + " (it has " +
         actuator_names(m) + ")");
  }
  return a;
}

void check_period(double period_s, int substeps, double timestep, const std::string& model_path) {
  if (substeps < 1) fail("substeps: expected an integer ≥ 1, got " + std::to_string(substeps));
  if (!(std::isfinite(period_s) && period_s > 0.0) ||
      std::abs(period_s - substeps * timestep) > kPeriodTolerance * period_s) {
    fail("period_s: expected substeps × timestep = " + std::to_string(substeps) + " × " +
         format_number(timestep) + " s = " + format_number(substeps * timestep) + " s (" +
         model_path + "), got " + format_number(period_s));
  }
}

double connect_gap(const mjModel* m, const mjData* d, int eq) noexcept {
  const int body[2] = {m->eq_obj1id[eq], m->eq_obj2id[eq]};
  mjtNum world[2][3];
  for (int k = 0; k < 2; ++k) {
    mju_rotVecMat(world[k], m->eq_data + mjNEQDATA * eq + 3 * k, d->xmat + 9 * body[k]);
    mju_addTo3(world[k], d->xpos + 3 * body[k]);
  }
  return std::hypot(world[0][0] - world[1][0], world[0][1] - world[1][1],
                    world[0][2] - world[1][2]);
}

int divergence_resets(const mjData* d) noexcept {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number +
         d->warning[mjWARN_BADQACC].number;
}

}  // namespace teleop::control::mujoco_detail

namespace teleop::control {

void MujocoModelDeleter::operator()(mjModel_* m) const noexcept { mj_deleteModel(m); }
void MujocoDataDeleter::operator()(mjData_* d) const noexcept { mj_deleteData(d); }

MujocoSimulation::MujocoSimulation(const std::string& model_path, double period_s, int substeps)
    : model_path_(model_path), period_s_(period_s), substeps_(substeps) {
  model_.reset(mujoco_detail::load(model_path));
  mujoco_detail::check_period(period_s, substeps, model_->opt.timestep, model_path);
  data_.reset(mj_makeData(model_.get()));
  if (!data_)
    mujoco_detail::fail("model_path: " + model_path + ": MuJoCo could not allocate its data");
}

double MujocoSimulation::time_s() const noexcept { return data_->time; }

}  // namespace teleop::control
