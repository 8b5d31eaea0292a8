# yaml-language-server: $schema=schemas/scenario.json
# Paper Scenario 1 (section 5, Table 4): SMC+PPC through the span morphing (xi 0 -> 1 over
# 10-60 s) and the climb 3000 -> 3150 m, under each of the five actuator fault cases.
# LOE from 30 s, bias from 50 s. Every field is documented in example.yaml.
study:
  name: scenario1
  description: SMC+PPC (paper-scenario1 gains) under the Table 4 fault cases 1-5, JSBSim plant

seed: 0

defaults:
  plant: jsbsim
  controller: smc_ppc
  preset: paper-scenario1        # eta = 0.06, c1 = 8, c2 = 0.2, k1 = 15, k2 = 5, mu1_inf = 0.86 deg, ...
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}

runs:
  - name: case1                  # healthy
    faults: {case: 1}
  - name: case2                  # lambda = 0.8, 1; bias 0.05 cos(0.01 t) rad, 0.5 cos(0.01 t)
    faults: {case: 2}
  - name: case3                  # lambda = 0.9, 0.8; bias 0.06, 0.6
    faults: {case: 3}
  - name: case4                  # lambda = 0.85, 0.85; bias 0.07, 0.7
    faults: {case: 4}
  - name: case5                  # lambda = 0.75, 0.75; bias 0.05, 0.5
    faults: {case: 5}
