# yaml-language-server: $schema=schemas/scenario.json
# Asymmetric morphing (issue 15): paper Scenario 2 (fault case 2, Table 5 gains) with SMC+PPC,
# and the left wing half's telescoping panel stuck from 30 s (at xi = 0.4) while the right one
# keeps extending to xi = 1. The lift and drag asymmetry rolls and yaws the aircraft (strip
# theory, docs/aero-data.md); the lateral-directional law (docs/lateral.md: bank hold with the
# ailerons, yaw damper and sideslip suppression with the rudder) holds the wings level, and the
# run "no-lateral" flies the same fault with the ailerons and rudder at 0. JSBSim only: the
# reduced model is longitudinal and refuses this file.
study:
  name: asymmetric-morphing
  description: Scenario 2 (SMC+PPC, fault case 2) with the left morphing panel stuck from 30 s, with and without the lateral law

seed: 0

defaults:
  plant: jsbsim
  controller: smc_ppc
  preset: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  morphing_fault: {side: left, kind: stuck, t_onset_s: 30.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}

runs:
  - name: smc_ppc
  - name: no-lateral
    lateral: none
