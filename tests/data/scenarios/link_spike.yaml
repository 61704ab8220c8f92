# The delayed default (scenarios/default_delayed.yaml) with a 300 ms delay
# spike: what tests/integration/run.sh lockstep_delayed runs through
# teleop_link against teleop_sim.
name: link_spike
duration_s: 30.0
period_s: 0.001
plant_substeps: 10
settle_s: 2.0
manipulators:
  - id: master
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    viscous_friction_Ns_per_m: 0.5
    coulomb_friction_N: 0.0
    current_limit_A: 50.0
    initial_position_m: 0.0
    # In SAFE the drive shorts its windings: K_t^2 / R = 1^2 / 0.2 ohm
    # (chosen) = 5 N s/m of damping instead of coasting.
    brake_damping_Ns_per_m: 5.0
    nominal: {mass_kg: 0.2, force_constant_N_per_A: 1.0,
              viscous_friction_Ns_per_m: 0.5, coulomb_friction_N: 0.0}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: slave
    role: slave
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    viscous_friction_Ns_per_m: 0.5
    coulomb_friction_N: 0.0
    current_limit_A: 50.0
    initial_position_m: 0.0
    brake_damping_Ns_per_m: 5.0  # as the master's
    nominal: {mass_kg: 0.2, force_constant_N_per_A: 1.0,
              viscous_friction_Ns_per_m: 0.5, coulomb_friction_N: 0.0}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 40.0, D: 100.0, limit: 1.0e4}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0472}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: sine, offset_m: 0.02, amplitude_m: 0.01, omega_rad_s: 1.0}
link:
  delay_s: 0.025
  jitter_s: 0.0025
  loss: 0.01
  seed: 1
  between: [[function_coordinator, master_node], [slave_node, plant_sim]]
  # 300 ms one way for 0.3 s from t = 1 s: the system HOLDs within
  # safety.max_delay_s and re-engages reengage_after_s after it.
  spikes: [{at_s: 1.0, for_s: 0.3, delay_s: 0.3}]
delay_compensation: tdpa
safety:
  hold_after_s: 0.02
  safe_after_s: 0.5
  brake_after_s: 0.05
  max_delay_s: 0.1
  reengage_after_s: 0.2
