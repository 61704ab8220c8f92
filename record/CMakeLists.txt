# What a run leaves behind: trace.csv, the metrics and summary.json, the
# printed summary, and the recording queue that keeps file I/O off the tick.
add_library(teleop_recording STATIC src/trace.cpp src/metrics.cpp src/link_metrics.cpp src/report.cpp)
target_include_directories(teleop_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_recording
  PUBLIC teleop_scenario nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE teleop_warnings)
