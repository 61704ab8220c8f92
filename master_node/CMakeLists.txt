add_executable(master_node main.cpp)
target_link_libraries(master_node PRIVATE teleop_process teleop_warnings)
install(TARGETS master_node)
