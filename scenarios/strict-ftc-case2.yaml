# yaml-language-server: $schema=schemas/scenario.json
# The four controllers against the strict (Table 5) envelopes in fault case 2 (issue 13's
# comparison figure, docs/ftc.md): smc_ppc_ftc strict, SMC+PPC with the paper's Table 5 gains,
# SMC and SMC-RL, unchanged. breach_rule saturate: every run flies the whole mission, so the
# figures show how far each error leaves +-mu(t) (mu1: 4.58 -> 0.57 deg, mu2: 0.5 -> 0.084 m/s).
#
#   mfv-jsb run scenarios/strict-ftc-case2.yaml       # errors.png: the errors against +-mu(t)
study:
  name: strict-ftc-case2
  description: smc_ppc_ftc strict vs SMC+PPC, SMC, SMC-RL (Table 5) under fault case 2, JSBSim plant

seed: 0

defaults:
  plant: jsbsim
  preset: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: saturate

runs:
  - name: smc_ppc_ftc
    controller: smc_ppc_ftc
    preset: strict
  - name: smc_ppc
    controller: smc_ppc
  - name: smc
    controller: smc
    envelope: strict
  - name: smc_rl
    controller: smc_rl
    envelope: strict
