# yaml-language-server: $schema=schemas/scenario.json
# Paper Scenario 2 (scenario2.yaml: SMC, SMC-RL and SMC+PPC under the case-2 faults, same run
# names) on the realistic plant (docs/realism.md): servo and engine lags, sensor noise, bias,
# lag, delay and quantization, Dryden turbulence (light, 1e-2 exceedance), a 1-cosine vertical
# gust at 60 s, panel point masses and span rules. All randomness comes from the seed below.
study:
  name: scenario2-realistic
  description: Scenario 2 (SMC vs SMC-RL vs SMC+PPC, fault case 2) on the realistic plant

seed: 0

defaults:
  plant: jsbsim
  preset: paper-scenario2
  envelope: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  realism: {profile: realistic}

runs:
  - name: smc
    controller: smc
  - name: smc_rl
    controller: smc_rl
  - name: smc_ppc
    controller: smc_ppc
