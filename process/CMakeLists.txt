# process/ holds the tick's loops in two layers:
#  - teleop_loops: the loops as plain classes and the in-process simulator,
#    without DDS, clocks or logging (unit-tested with synthetic samples);
#  - teleop_process: the DDS-facing adapters of the four processes (plant_sim,
#    the nodes, the function coordinator) and the recorder, shared by their
#    thin mains and the launcher. Uses transport/ for every DDS call; never
#    includes dds/dds.h.
add_library(teleop_loops STATIC
  src/clock_offset.cpp
  src/inprocess.cpp
  src/per_node_server.cpp
)
target_include_directories(teleop_loops PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_loops PUBLIC teleop_scenario teleop_recording PRIVATE teleop_warnings)

add_library(teleop_process STATIC
  src/common.cpp
  src/wire.cpp
  src/service.cpp
  src/node_loop.cpp
  src/coordinator_loop.cpp
  src/plant_loop.cpp
  src/topics.cpp
  src/peers.cpp
  src/node_process.cpp
  src/drive_node.cpp
  src/drive_site.cpp
  src/local_drive.cpp
  src/coordinator_process.cpp
  src/plant_process.cpp
  src/recorder.cpp
  src/link_bridge.cpp
  src/link_process.cpp
)
target_include_directories(teleop_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_process
  PUBLIC teleop_loops teleop_launcher teleop_transport CLI11::CLI11
  PRIVATE teleop_drive teleop_warnings Threads::Threads)
