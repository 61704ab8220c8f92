// What the MuJoCo plants (mujoco_plant.hpp, mujoco_platform.hpp) share in
// their interfaces: the setup error and the owning handles of a model and of
// its data.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

struct mjModel_;
struct mjData_;

namespace teleop::control {

// Setup errors of the plant. The message is one line naming the field and the
// bad value (a MuJoCo parser message is included with its line breaks
// replaced by "; ").
class MujocoPlantError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// mj_deleteModel, mj_deleteData.
struct MujocoModelDeleter {
  void operator()(mjModel_* m) const noexcept;
};
struct MujocoDataDeleter {
  void operator()(mjData_* d) const noexcept;
};
using MujocoModelPtr = std::unique_ptr<mjModel_, MujocoModelDeleter>;
using MujocoDataPtr = std::unique_ptr<mjData_, MujocoDataDeleter>;

// What each MuJoCo plant owns: its model (its own copy, into which it
// writes the drives' parameters), the model's data, and the control period
// it holds its inputs over.
class MujocoSimulation {
 public:
  double time_s() const noexcept;
  double period_s() const noexcept { return period_s_; }
  int substeps() const noexcept { return substeps_; }

  // The simulation itself, for tests and diagnostics.
  const mjModel_* model() const noexcept { return model_.get(); }
  const mjData_* data() const noexcept { return data_.get(); }

 protected:
  // Loads the model, checks that period_s is substeps × its timestep
  // (relative 1e-9) and makes its data. Throws MujocoPlantError on
  // model_path (a missing file, MuJoCo's parser message), period_s or
  // substeps.
  MujocoSimulation(const std::string& model_path, double period_s, int substeps);
  ~MujocoSimulation() = default;
  MujocoSimulation(MujocoSimulation&&) noexcept = default;
  MujocoSimulation& operator=(MujocoSimulation&&) noexcept = default;

  std::string model_path_;
  MujocoModelPtr model_;
  MujocoDataPtr data_;
  double period_s_ = 0.0;
  int substeps_ = 0;
};

}  // namespace teleop::control
