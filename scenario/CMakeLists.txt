# Scenario loading and validation (DESIGN.md §4), and the builders that turn a
# scenario into the control library's objects. No DDS, no output files.
add_library(teleop_scenario STATIC src/scenario.cpp src/builders.cpp src/requests.cpp src/link_ends.cpp)
target_include_directories(teleop_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_scenario PUBLIC teleop_control teleop_mujoco teleop_drive PRIVATE yaml-cpp teleop_warnings)
