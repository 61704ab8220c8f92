# The command-line tools' shared parts: exit codes, progress, output
# directories and CPU pinning (cli), the child-process spawner and the
# supervisor of teleop_launch, and the plot.
#
# teleop_stop_signals, the one SIGINT/SIGTERM path, is a library of its own
# without dependencies: transport/ (ShutdownSignal) builds its DDS wake-up on
# it, and the tools get it through teleop_launcher.
add_library(teleop_stop_signals STATIC src/stop_signals.cpp)
target_include_directories(teleop_stop_signals PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_stop_signals PRIVATE teleop_warnings)

add_library(teleop_launcher STATIC src/cli.cpp src/spawn.cpp src/supervisor.cpp src/plot.cpp)
target_include_directories(teleop_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_launcher
  PUBLIC teleop_stop_signals teleop_recording spdlog::spdlog Threads::Threads
  PRIVATE teleop_warnings)
