# Config loading + validation, recorder, metrics, plotting, logging, CLI helpers,
# the recording queue (its writer thread needs Threads).
file(GLOB TELEOP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(teleop_runtime STATIC ${TELEOP_RUNTIME_SOURCES})
target_include_directories(teleop_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_runtime
  PUBLIC teleop_control spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE yaml-cpp teleop_warnings)
