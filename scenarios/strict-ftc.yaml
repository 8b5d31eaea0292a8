# yaml-language-server: $schema=schemas/scenario.json
# The strict funnel held under faults: the fault-tolerant SMC+PPC (smc_ppc_ftc, preset strict,
# delta = 1 on both channels, so the guaranteed band IS the plotted +-mu(t) of Table 5:
# mu1: 4.58 -> 0.57 deg, mu2: 0.5 -> 0.084 m/s) through the span morphing and the climb, under
# each of the five Table 4 fault cases (LOE from 30 s, bias from 50 s). A funnel breach stops
# the run (breach_rule: stop), so status ok means e1 and e2 stayed inside +-mu(t) at every step.
# Design and results: docs/ftc.md. Every field is documented in example.yaml.
#
#   mfv-jsb run scenarios/strict-ftc.yaml
study:
  name: strict-ftc
  description: smc_ppc_ftc (strict, delta = 1) under the Table 4 fault cases 1-5, JSBSim plant

seed: 0

defaults:
  plant: jsbsim
  controller: smc_ppc_ftc
  preset: strict
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: stop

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
