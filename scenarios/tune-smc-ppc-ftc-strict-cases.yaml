# yaml-language-server: $schema=schemas/scenario.json
# Training cases of tune-smc-ppc-ftc-strict.yaml: the fault-tolerant SMC+PPC (smc_ppc_ftc,
# strict) under the Table 4 fault cases 1-5 on the reduced plant, breaches flown through
# (breach_rule saturate), so a candidate that leaves the funnel is graded by how long it stays out.
study:
  name: tune-smc-ppc-ftc-strict-cases
  description: smc_ppc_ftc strict under Table 4 cases 1-5, reduced plant, breaches flown through

seed: 0

defaults:
  plant: reduced
  controller: smc_ppc_ftc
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
