# yaml-language-server: $schema=schemas/scenario.json
# The strict funnel on the realistic plant (issue 13 item 2, second file): smc_ppc_ftc under
# the five Table 4 fault cases (LOE from 30 s, bias from 50 s) on JSBSim with the realism
# profile `realistic` (docs/realism.md: servo and engine lags, sensor noise, bias, lag, delay
# and quantization, light Dryden turbulence, a 1-cosine gust at 60 s, panel masses, span rules).
# The band is the strict one of Table 5, never widened: mu1 4.58 -> 0.57 deg, mu2 0.5 ->
# 0.084 m/s, delta = 1. The envelope metrics judge the TRUE errors (docs/ftc.md section 6).
# breach_rule saturate: every run flies the whole mission, so the fractions inside +-mu show
# how much of the funnel is kept. Each case is flown with preset strict-realistic (designed
# for this hardware) and, for comparison, with the ideal-plant preset strict.
#
#   mfv-jsb run scenarios/strict-ftc-realistic.yaml
#
# Measured (docs/ftc.md section 6): with strict-realistic the true e1 stays inside +-mu1 at
# every step in every case (max 0.51-0.73 mu1); the true e2 does not (inside +-mu2 6-7 % of the
# time, max 5.1-5.2 m/s): the airspeed sensor's bias (0.5 m/s) and the turbulence's airspeed
# fluctuations (sigma_u 1.84 m/s) are 6x and 22x mu2_inf. The ideal preset leaves the alpha
# tables at 2.3 s. The controller reads the applied elevator and throttle through the
# actuator-position sensors (docs/realism.md section 3).
study:
  name: strict-ftc-realistic
  description: smc_ppc_ftc (strict funnel) under the Table 4 fault cases 1-5, JSBSim, realism profile realistic

seed: 0

defaults:
  plant: jsbsim
  controller: smc_ppc_ftc
  preset: strict-realistic
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}
  breach_rule: saturate
  realism: {profile: realistic}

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
  - name: case4-ideal-preset     # the ideal-plant preset on the same plant, for comparison
    faults: {case: 4}
    preset: strict
