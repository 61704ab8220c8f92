# The drive interface and its registry: no DDS, scenario or logging here.
add_library(teleop_drive STATIC src/drive.cpp)
target_include_directories(teleop_drive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_drive PRIVATE teleop_warnings)
