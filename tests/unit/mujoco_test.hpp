// What the MuJoCo plants' tests share: the setup error a plant is refused
// with, and the determinism check.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

#include "teleop/control/mujoco_types.hpp"

namespace teleop::test {

// The what() of the MujocoPlantError that building a PlantT from `config`
// throws ("(nothing thrown)" when it builds).
template <typename PlantT, typename Config>
std::string mujoco_error(const Config& config) {
  try {
    PlantT plant(config);
  } catch (const control::MujocoPlantError& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

// `message` is one line and holds every one of `parts`.
inline void expect_one_line_containing(const std::string& message,
                                       const std::vector<std::string>& parts) {
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  for (const std::string& part : parts) {
    EXPECT_NE(message.find(part), std::string::npos)
        << "missing \"" << part << "\" in: " << message;
  }
}

// Runs step(plant, k) for k = 0 … periods − 1 on a, then on b, then on a
// again after a.reset(), and expects the three runs' qpos and qvel, period
// by period, to be bit-identical.
template <typename PlantT, typename Step>
void expect_bit_identical_runs(PlantT& a, PlantT& b, int periods, Step&& step) {
  std::vector<double> first;
  for (int run = 0; run < 3; ++run) {
    PlantT& plant = run == 1 ? b : a;
    if (run == 2) a.reset();
    std::vector<double> trace;
    for (int k = 0; k < periods; ++k) {
      step(plant, k);
      const mjModel* m = plant.model();
      const mjData* d = plant.data();
      trace.insert(trace.end(), d->qpos, d->qpos + m->nq);
      trace.insert(trace.end(), d->qvel, d->qvel + m->nv);
    }
    if (run == 0) {
      first = std::move(trace);
      continue;
    }
    ASSERT_EQ(trace.size(), first.size());
    EXPECT_EQ(std::memcmp(trace.data(), first.data(), trace.size() * sizeof(double)), 0)
        << "run " << run;
  }
}

}  // namespace teleop::test
