# Integration tests over loopback DDS. Each test runs on its own domain id
# (listed here) so that ctest -j can run them side by side.
add_executable(inject_bad_samples inject_bad_samples.cpp)
target_link_libraries(inject_bad_samples PRIVATE teleop_process teleop_warnings)

set(RUN ${CMAKE_CURRENT_SOURCE_DIR}/run.sh)
function(teleop_integration name domain)
  add_test(NAME integration.${name}
           COMMAND bash ${RUN} ${name} ${domain} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${ARGN})
  set_tests_properties(integration.${name} PROPERTIES LABELS integration TIMEOUT 300)
endfunction()

# Lockstep over DDS equals the in-process run byte for byte (durations of a
# few thousand ticks each).
teleop_integration(lockstep_default 150 default 3)
teleop_integration(lockstep_thesis_position_control 151 thesis_position_control 3)
teleop_integration(lockstep_thesis_force_control 152 thesis_force_control 0.4)
teleop_integration(lockstep_thesis_smc_sim1 153 thesis_smc_sim1 0.4)
teleop_integration(lockstep_thesis_smc_sim2 154 thesis_smc_sim2 0.4)
teleop_integration(lockstep_thesis_rigid_coupling 155 thesis_rigid_coupling 3)
teleop_integration(lockstep_thesis_three_legged 162 thesis_three_legged 0.3)
teleop_integration(lockstep_virtual_spring 170 virtual_spring 3)
teleop_integration(lockstep_scaled_micro 171 scaled_micro 3)
# Both phase switches (at_s 9 s, and the `when` near 12.4 s).
teleop_integration(lockstep_switching 172 switching 13)
# A load between the arms and hands: one plant simulates the coupled bodies.
teleop_integration(lockstep_thesis_grasp 173 thesis_grasp 2)
teleop_integration(lockstep_thesis_grasp_inertia 174 thesis_grasp_inertia 1.2)
# The grasp switch at 10 s and the carry switch at 20 s, with a hand push after it.
teleop_integration(lockstep_thesis_switching 175 thesis_switching 22.1)
# A clutch stroke and its release (indexing: keep_offset).
teleop_integration(lockstep_clutch 176 clutch 5)
# The pantograph on the MuJoCo plant: one plant_sim simulates both motor joints.
teleop_integration(lockstep_pantograph_xy_tracking 178 pantograph_xy_tracking 1)
# Two pantographs, four joint nodes, through the first contact (from 0.55 s).
teleop_integration(lockstep_pantograph_bilateral 179 pantograph_bilateral 1.2)
# The three-legged platform on MuJoCo with noise forces and the DOBs in
# function space; the bilateral pair with a cutoff per function.
teleop_integration(lockstep_thesis_three_legged_function_dob 181 thesis_three_legged_function_dob 0.3)
teleop_integration(lockstep_bilateral_function_dob 182 bilateral_function_dob 3)
# Local drives (each node simulates its own manipulator and releases its
# site's ticks; no plant_sim): the scenario key, and --drive local on
# scenarios that have no coupled plant; one site local and one over DDS.
teleop_integration(lockstep_local_drives 183 local_drives 3)
teleop_integration(lockstep_local_thesis_position_control 184 thesis_position_control 3 --drive local)
teleop_integration(lockstep_local_thesis_force_control 185 thesis_force_control 0.4 --drive local)
teleop_integration(lockstep_local_thesis_smc_sim2 186 thesis_smc_sim2 0.4 --drive local)
teleop_integration(lockstep_local_switching 187 switching 13 --drive local)
teleop_integration(lockstep_local_clutch 188 clutch 5 --drive local)
teleop_integration(lockstep_local_bilateral_function_dob 189 bilateral_function_dob 3 --drive local)
teleop_integration(lockstep_mixed_drives 190)
# The inner loop (0.1 ms in a 1 ms tick) in the nodes of local drives.
teleop_integration(lockstep_bilateral_inner_loop 195 bilateral_inner_loop 1.5)
teleop_integration(drive_errors 191)
teleop_integration(link_errors 197)
# The link over DDS: two sites on two domains (214, 215) with teleop_link
# between them, byte for byte as teleop_sim.
teleop_integration(lockstep_delayed 214)
# teleop_link's refusals, its startup timeout and SIGINT (domains 198 and 199).
teleop_integration(link_bridge_errors 198)
# The example serial drive on its simulated device in a realtime run (serial).
add_test(NAME integration.example_drive
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/example_drive.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 193)
set_tests_properties(integration.example_drive PROPERTIES LABELS integration TIMEOUT 120
                     RUN_SERIAL TRUE)
# teleop_ctl during a lockstep run, replayed by teleop_sim --events.
teleop_integration(operator_requests 177)
teleop_integration(startup_order 156)
teleop_integration(two_systems 157)
teleop_integration(scenario_mismatch 158)
teleop_integration(bad_samples 159)
# An inner loop runs in process only: the processes refuse it (exit 2).
teleop_integration(inner_period_refused 194)
teleop_integration(realtime_default 160)
teleop_integration(realtime_local_drives 192)
teleop_integration(realtime_inner_loop 196)
teleop_integration(realtime_pantograph_bilateral 180)
# The link in realtime: teleop_link between domains 218 and 219.
teleop_integration(realtime_delayed 218)
teleop_integration(child_failure 161)
# Fail-safe behaviour in realtime mode (timing-sensitive: run one at a time).
teleop_integration(fault_coordinator_kill 163)
teleop_integration(fault_coordinator_restart 164)
teleop_integration(fault_slave_kill 165)
teleop_integration(fault_stall 166)
teleop_integration(fault_packet_loss 167)
teleop_integration(fault_standby 168)
teleop_integration(fault_impersonator 169)
set_tests_properties(integration.realtime_default integration.realtime_pantograph_bilateral
  integration.realtime_delayed
  integration.realtime_local_drives integration.realtime_inner_loop
  integration.fault_coordinator_kill integration.fault_standby
  integration.fault_impersonator
  integration.fault_coordinator_restart integration.fault_slave_kill integration.fault_stall
  integration.fault_packet_loss PROPERTIES RUN_SERIAL TRUE)

# Deployment checks (tests/integration/two_host.sh, security.sh): the two
# sites in two network namespaces (needs root: skipped otherwise), and DDS
# Security over loopback with a passive listener (needs CAP_NET_RAW). Exit
# code 77 means skipped. Serial: both measure realtime figures. two_host runs
# its 13 realtime cases and baselines 7 s each (the 200 ppm skew sweeps a
# whole period in 5 s): 7 s instead of the script's 10 keeps the test run
# within its budget.
add_test(NAME integration.two_host
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/two_host.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} 189 7)
set_tests_properties(integration.two_host PROPERTIES LABELS integration TIMEOUT 400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
add_test(NAME integration.security
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/security.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} 188 10)
set_tests_properties(integration.security PROPERTIES LABELS integration TIMEOUT 400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# teleop_record, the recorder as a process of its own, records a run whose
# processes were started on their own (tests/integration/record_standalone.sh).
add_test(NAME integration.record_standalone
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/record_standalone.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} 187)
set_tests_properties(integration.record_standalone PROPERTIES LABELS integration TIMEOUT 120)
