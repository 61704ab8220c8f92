add_executable(teleop_launch main.cpp options.cpp plan.cpp launch.cpp)
target_link_libraries(teleop_launch PRIVATE teleop_process teleop_warnings Threads::Threads)
install(TARGETS teleop_launch)
