# The command-line tools' shared parts: exit codes, progress, output
# directories and CPU pinning (cli), the child-process spawner and the
# supervisor of teleop_launch, the plot, and what a run writes besides its
# trace (outputs).
#
# teleop_stop_signals, the one SIGINT/SIGTERM path, is a library of its own
# without dependencies: transport/ (ShutdownSignal) builds its DDS wake-up on
# it, and the tools get it through teleop_launcher.
add_library(teleop_stop_signals STATIC src/stop_signals.cpp)
target_include_directories(teleop_stop_signals PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_stop_signals PRIVATE teleop_warnings)

add_library(teleop_launcher STATIC src/cli.cpp src/spawn.cpp src/supervisor.cpp src/plot.cpp src/outputs.cpp)
target_include_directories(teleop_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_launcher
  PUBLIC teleop_stop_signals teleop_recording CLI11::CLI11 spdlog::spdlog Threads::Threads
  PRIVATE teleop_warnings)

# The plot's gnuplot script: installed under share/teleop (deploy/), found at
# run time there, relative to the executable, or else in this source tree.
file(RELATIVE_PATH teleop_plot_script_from_bin
     /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${CMAKE_INSTALL_DATADIR}/teleop/teleop_plot.gp)
target_compile_definitions(teleop_launcher PRIVATE
  TELEOP_PLOT_SCRIPT_FROM_BIN="${teleop_plot_script_from_bin}"
  TELEOP_PLOT_SCRIPT_IN_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}/plot/teleop_plot.gp")
