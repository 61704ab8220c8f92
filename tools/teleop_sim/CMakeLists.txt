add_executable(teleop_sim main.cpp)
target_link_libraries(teleop_sim PRIVATE teleop_runtime CLI11::CLI11 teleop_warnings)
install(TARGETS teleop_sim)
