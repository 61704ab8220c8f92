# The command-line tools' shared parts: exit codes, stop signals, progress,
# output directories and CPU pinning (cli), the child-process supervisor of
# teleop_launch, the plot, and what a run writes besides its trace (outputs).
add_library(teleop_launcher STATIC src/cli.cpp src/supervisor.cpp src/plot.cpp src/outputs.cpp)
target_include_directories(teleop_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_launcher
  PUBLIC teleop_recording CLI11::CLI11 spdlog::spdlog Threads::Threads
  PRIVATE teleop_warnings)
