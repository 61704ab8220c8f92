add_executable(teleop_record main.cpp)
target_link_libraries(teleop_record PRIVATE teleop_process teleop_warnings Threads::Threads)
install(TARGETS teleop_record)
