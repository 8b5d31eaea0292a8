# yaml-language-server: $schema=schemas/scenario.json
# Training cases of scenarios/tune-smc-ppc-strict.yaml: SMC+PPC with the `strict` preset
# (delta ~ 1: the guaranteed band is the plotted band +-mu) under the paper's five Table 4
# fault cases, on the reduced plant, with Scenario 2's morphing and disturbances.
# breach_rule: saturate flies every run to its end (a breach is recorded, not a stop), so the
# objective sees how long a run stays outside the funnel, not only whether it left it.
study:
  name: tune-smc-ppc-strict-cases
  description: SMC+PPC strict under Table 4 cases 1-5, reduced plant, breaches flown through

seed: 0

defaults:
  plant: reduced
  controller: smc_ppc
  preset: strict
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: saturate

runs:
  - {name: case1, faults: {case: 1}}
  - {name: case2, faults: {case: 2}}
  - {name: case3, faults: {case: 3}}
  - {name: case4, faults: {case: 4}}
  - {name: case5, faults: {case: 5}}
