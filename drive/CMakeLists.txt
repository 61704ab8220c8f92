# The drive interface and its registry: no DDS, scenario or logging here.
add_library(teleop_drive STATIC src/drive.cpp)
target_include_directories(teleop_drive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_drive PRIVATE teleop_warnings)

# A documented example of a user's drive: a framed serial protocol, and the
# simulated device that answers it (tests, and running with no hardware).
add_library(teleop_example_drive STATIC example/fd_io.cpp example/example_serial_drive.cpp
                                        example/simulated_device.cpp example/register_example_drive.cpp)
target_include_directories(teleop_example_drive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/example)
target_link_libraries(teleop_example_drive PUBLIC teleop_drive Threads::Threads PRIVATE teleop_warnings)

# The example's node executable: a node main that registers the drive.
add_executable(example_drive_node example/example_drive_node.cpp)
target_link_libraries(example_drive_node PRIVATE teleop_example_drive teleop_process teleop_warnings)
