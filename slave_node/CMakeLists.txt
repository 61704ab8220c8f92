add_executable(slave_node main.cpp)
target_link_libraries(slave_node PRIVATE teleop_process teleop_warnings)
install(TARGETS slave_node)
