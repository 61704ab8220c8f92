add_executable(teleop_ctl main.cpp)
target_link_libraries(teleop_ctl PRIVATE teleop_process CLI11::CLI11 teleop_warnings)
install(TARGETS teleop_ctl)
