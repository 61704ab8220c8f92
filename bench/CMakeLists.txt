# Benchmarks (docs/performance.md). teleop_bench is the in-process Google
# Benchmark part; bench/run.sh runs it together with the distributed
# measurements (ddsperf, lockstep, realtime, scaling, memory) and writes
# bench/results/latest.json.
find_package(benchmark REQUIRED)

# The project root, whether this directory is added by the top-level
# CMakeLists or by a wrapper project.
get_filename_component(TELEOP_BENCH_ROOT ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)

file(GLOB TELEOP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(teleop_bench ${TELEOP_BENCH_SOURCES})
target_link_libraries(teleop_bench PRIVATE teleop_loops teleop_control benchmark::benchmark
                      teleop_warnings)
target_compile_definitions(teleop_bench PRIVATE TELEOP_SOURCE_DIR="${TELEOP_BENCH_ROOT}")
