find_package(GTest REQUIRED)
include(GoogleTest)

set(TELEOP_SOURCE_DIR ${PROJECT_SOURCE_DIR})

# One executable per unit-test file tests/unit/test_<unit>.cpp.
file(GLOB TELEOP_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${TELEOP_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE teleop_loops teleop_launcher teleop_control GTest::gtest GTest::gtest_main
                        teleop_warnings)
  if(TARGET teleop_transport)
    target_link_libraries(${name} PRIVATE teleop_transport)
  endif()
  if(TARGET teleop_process)
    target_link_libraries(${name} PRIVATE teleop_process)
  endif()
  target_compile_definitions(${name} PRIVATE
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TELEOP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()

# test_thesis_table reads docs/thesis.md's keys in the scenario files with yaml-cpp itself.
target_link_libraries(test_thesis_table PRIVATE yaml-cpp)
# test_mujoco_plant simulates models/pantograph.xml with MuJoCo.
target_link_libraries(test_mujoco_plant PRIVATE teleop_mujoco)
# test_mujoco_platform simulates models/three_legged.xml with MuJoCo.
target_link_libraries(test_mujoco_platform PRIVATE teleop_mujoco)
# test_task_space runs the task-space loads in MuJoCo's joint plant.
target_link_libraries(test_task_space PRIVATE teleop_mujoco)
# test_example_drive runs the example serial drive against its simulated device.
target_link_libraries(test_example_drive PRIVATE teleop_example_drive)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# The benchmark scripts as a smoke test in every test run: bench/run.sh
# --quick (seconds-long runs, no targets judged, DDS domains 200-212).
# Serial: it starts realtime runs and measures.
if(TARGET teleop_bench)
  add_test(NAME bench.quick
           COMMAND bash ${PROJECT_SOURCE_DIR}/bench/run.sh ${PROJECT_BINARY_DIR} --quick
                   --out ${PROJECT_BINARY_DIR}/bench/quick.json --domain-base 200)
  set_tests_properties(bench.quick PROPERTIES LABELS bench TIMEOUT 400 RUN_SERIAL TRUE)
endif()

# No function longer than 80 lines in the control code, the process loops, the tools and the
# libraries they share (tests/function_length.py says which and where).
add_test(NAME style.function_length
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/function_length.py ${PROJECT_SOURCE_DIR} 80
                 control drive process tools launch record scenario transport)
set_tests_properties(style.function_length PROPERTIES LABELS style)

# The C++ sources as clang-format makes them with the root .clang-format
# (tests/format_check.sh lists the files that differ). Skipped where
# clang-format 14 is not installed.
add_test(NAME format.clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/tests/format_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format.clang_format PROPERTIES LABELS format TIMEOUT 300 SKIP_RETURN_CODE 77)

# docs/control.md's robot- vs function-space observer tables are what
# `./teleop compare` makes of the shipped files (six 10 s platform runs and
# four 60 s bilateral ones on one core, about 20 s).
add_test(NAME docs.compare_observers
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/compare_observers.py ${PROJECT_BINARY_DIR}
                 --check --jobs 1)
set_tests_properties(docs.compare_observers PROPERTIES LABELS docs TIMEOUT 300)

# docs/control.md's inner-loop table is what `./teleop compare` makes of
# bilateral_inner_loop.yaml and default.yaml (nine 60 s runs on one core,
# about 9 s).
add_test(NAME docs.compare_inner_loop
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/compare_inner_loop.py ${PROJECT_BINARY_DIR}
                 --check --jobs 1)
set_tests_properties(docs.compare_inner_loop PROPERTIES LABELS docs TIMEOUT 300)

# docs/control.md's delay study table is what `./teleop compare` makes of
# default_delayed.yaml (24 variants of its 30 s on two cores, 2 to 5 s).
add_test(NAME docs.compare_delay
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/compare_delay.py ${PROJECT_BINARY_DIR}
                 --check --jobs 2)
set_tests_properties(docs.compare_delay PROPERTIES LABELS docs TIMEOUT 300)
