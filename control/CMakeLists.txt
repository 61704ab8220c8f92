add_library(teleop_control STATIC
  src/signal.cpp
  src/params.cpp
  src/text.cpp
  src/function_space.cpp
  src/node_controller.cpp
  src/node_safety.cpp
  src/coordinator.cpp
  src/plant.cpp
  src/kinematics.cpp
  src/task_space.cpp
  src/link.cpp
  src/tdpa.cpp
)
target_include_directories(teleop_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_control PUBLIC Eigen3::Eigen PRIVATE teleop_warnings)

# The MuJoCo multibody plant, apart so that teleop_control stays free of MuJoCo.
add_library(teleop_mujoco STATIC src/mujoco_common.cpp src/mujoco_plant.cpp src/mujoco_platform.cpp)
target_link_libraries(teleop_mujoco PUBLIC teleop_control mujoco::mujoco PRIVATE teleop_warnings)
