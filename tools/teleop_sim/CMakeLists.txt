add_executable(teleop_sim main.cpp)
target_link_libraries(teleop_sim PRIVATE teleop_loops teleop_launcher CLI11::CLI11 teleop_warnings)
install(TARGETS teleop_sim)
