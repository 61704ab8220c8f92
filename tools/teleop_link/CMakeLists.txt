add_executable(teleop_link main.cpp)
target_link_libraries(teleop_link PRIVATE teleop_process teleop_warnings Threads::Threads)
install(TARGETS teleop_link)
