# yaml-language-server: $schema=schemas/scenario.json
# The arms of campaign-strict-realistic.yaml: campaign-strict-arms.yaml's fault-tolerant arm on
# the realistic plant (docs/realism.md), with the preset designed for it (strict-realistic; the
# same strict band), and the paper's SMC+PPC (Table 5) for comparison. Each sample's sensor
# noise and turbulence come from the sample's own seed. breach_rule saturate.
study:
  name: campaign-strict-realistic-arms
  description: base study of campaign-strict-realistic.yaml (case 4 faults, realism realistic)

defaults:
  plant: reduced
  faults: {case: 4}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: saturate
  realism: {profile: realistic}

runs:
  - name: smc_ppc_ftc_strict_realistic
    controller: smc_ppc_ftc
    preset: strict-realistic
  - name: smc_ppc_paper2
    controller: smc_ppc
    preset: paper-scenario2
