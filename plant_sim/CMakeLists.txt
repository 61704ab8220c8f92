add_executable(plant_sim main.cpp)
target_link_libraries(plant_sim PRIVATE teleop_process teleop_warnings)
install(TARGETS plant_sim)
