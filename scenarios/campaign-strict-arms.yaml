# yaml-language-server: $schema=schemas/scenario.json
# The arms of campaign-strict.yaml: the fault-tolerant SMC+PPC (smc_ppc_ftc, strict) against the
# paper's controllers, unchanged: SMC+PPC with its two paper presets and with strict, SMC and
# SMC-RL. Judged bands: SMC+PPC arms by their own envelopes (paper-scenario1: mu1_inf 0.86 deg,
# mu2_inf 0.104 m/s; the others Table 5: mu1 4.58 -> 0.57 deg, mu2 0.5 -> 0.084 m/s); SMC and
# SMC-RL by the strict (Table 5) envelopes. breach_rule saturate: every arm flies the whole
# mission, so a breach shows in the envelope fractions (compliance = inside +-mu at every step).
study:
  name: campaign-strict-arms
  description: base study of campaign-strict.yaml (case 4 faults, Table 4's largest)

defaults:
  plant: reduced
  faults: {case: 4}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: saturate

runs:
  - name: smc_ppc_ftc_strict
    controller: smc_ppc_ftc
    preset: strict
  - name: smc_ppc_paper1
    controller: smc_ppc
    preset: paper-scenario1
  - name: smc_ppc_paper2
    controller: smc_ppc
    preset: paper-scenario2
  - name: smc_ppc_strict
    controller: smc_ppc
    preset: strict
  - name: smc
    controller: smc
    preset: paper-scenario2
    envelope: strict
  - name: smc_rl
    controller: smc_rl
    preset: paper-scenario2
    envelope: strict
