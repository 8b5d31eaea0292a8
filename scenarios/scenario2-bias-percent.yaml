# yaml-language-server: $schema=schemas/scenario.json
# Sensitivity variant of Scenario 2 [choice]: the throttle bias of fault case 2 read as 0.5 % of
# full throttle (u2* = 0.005 cos(0.01 t)) instead of paper-model.md's 0.5 (50 %). Everything else
# as scenarios/scenario2.yaml. With the 50 % reading SMC+PPC's speed error is 0.15 m/s (it leaves
# +-mu2); with this reading it is set by the throttle saturating in the climb at ~12 s.
study:
  name: scenario2-bias-percent
  description: Scenario 2 with the throttle bias read as 0.5 % of full throttle, JSBSim plant

seed: 0

defaults:
  plant: jsbsim
  preset: paper-scenario2
  envelope: paper-scenario2
  faults:
    elevator: {lambda: 0.8, t_loe_s: 30.0, bias: {shape: cos, amplitude: 0.05, omega_rad_s: 0.01}, t_bias_s: 50.0}
    throttle: {lambda: 1.0, bias: {shape: cos, amplitude: 0.005, omega_rad_s: 0.01}, t_bias_s: 50.0}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}

runs:
  - name: smc
    controller: smc
  - name: smc_rl
    controller: smc_rl
  - name: smc_ppc
    controller: smc_ppc
