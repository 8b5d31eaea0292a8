# yaml-language-server: $schema=schemas/scenario.json
# Paper Scenario 2 (section 5, Table 5): SMC, SMC-RL and SMC+PPC under the case-2 faults
# (elevator 80 % from 30 s; biases 0.05 cos(0.01 t) rad and 0.5 cos(0.01 t) from 50 s).
# All three are judged against the SMC+PPC paper-scenario2 envelopes
# (mu1: 4.58 -> 0.57 deg, mu2: 0.5 -> 0.084 m/s). Every field is documented in example.yaml.
study:
  name: scenario2
  description: SMC vs SMC-RL vs SMC+PPC (Table 5 gains) under fault case 2, JSBSim plant

seed: 0

defaults:
  plant: jsbsim
  preset: paper-scenario2
  envelope: paper-scenario2
  faults: {case: 2}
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
