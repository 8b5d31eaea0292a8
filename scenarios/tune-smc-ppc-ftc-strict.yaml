# yaml-language-server: $schema=schemas/tune.json
# Tune the fault-tolerant SMC+PPC's `strict` preset (smc_ppc_ftc, delta = 1, docs/ftc.md) over
# Table 4-like dispersions, on the batched reduced model; validated on held-out samples on the
# reduced plant and on a JSBSim subset (issue 14, item 4's second file).
#
#   mfv-jsb tune scenarios/tune-smc-ppc-ftc-strict.yaml --workers 2   # -> runs/tune-smc-ppc-ftc-strict/
#
# Known before tuning: `strict` already holds the strict funnel in the five Table 4 cases and in
# the campaign-strict dispersions (docs/ftc.md), so compliance is the constraint and the search
# trades what the hedge costs: altitude lag (max |h - h_d|) against speed error. It covers the
# observer bandwidths (F1), the hedge (F6-F8), the switching gains that now only face the
# observer's residual (F4-F5) and the velocity gains; the envelopes are not tunable.
tune:
  name: tune-smc-ppc-ftc-strict
  description: smc_ppc_ftc strict preset, tuned for altitude tracking inside the strict funnel under Table 4 cases with dispersions

controller: smc_ppc_ftc
preset: strict
scenario: tune-smc-ppc-ftc-strict-cases.yaml   # five runs: Table 4 cases 1-5, breaches flown through

gains:                                         # unit-cube bounds; log where the gain spans decades
  L1:              {low: 5.0,   high: 40.0, scale: log}   # attitude observer bandwidth [1/s], F1
  L2:              {low: 5.0,   high: 40.0, scale: log}   # velocity observer bandwidth [1/s], F1
  eta1:            {low: 0.1,   high: 5.0,  scale: log}   # attitude switching gain [deg/s^2]
  eta2:            {low: 0.01,  high: 1.0,  scale: log}   # velocity switching gain [m/s^2]
  k2:              {low: 1.0,   high: 20.0, scale: log}   # velocity reaching gain [1/s]
  hedge_gain:      {low: 0.5,   high: 8.0,  scale: log}   # hedge integral gain K, F6
  hedge_lead:      {low: 1.0,   high: 40.0, scale: log}   # hedge lead K_P [m], F8
  throttle_margin: {low: 0.01,  high: 0.15}               # throttle reserve kept [-]
  hedge_release:   {low: 0.2,   high: 3.0,  scale: log}   # give-back rate cap [m/s], F7

objective:                                     # J = sum of weight x term; lexicographic in effect
  noncompliant: 1000          # fraction of runs leaving +-mu on either channel (first)
  outside_time: 100           # fraction of the run spent outside (graded progress towards it)
  max_abs_h_err: 1            # m: the altitude the hedge gives up
  rms_e2: 10                  # m/s
  rms_e1_deg: 1               # deg

optimizer: {method: cma-es, population: 12, generations: 20, sigma0: 0.25}
seed: 15

training:
  samples: 20
  seed: 1
  dispersions:                # Table 4's cases keep their effectiveness and bias levels; onsets,
                              # disturbance, plant uncertainty and initial offsets are dispersed
    elevator.t_loe_s:       {uniform: {low: 20.0, high: 40.0}}
    throttle.t_loe_s:       {uniform: {low: 20.0, high: 40.0}}
    elevator.t_bias_s:      {uniform: {low: 40.0, high: 60.0}}
    throttle.t_bias_s:      {uniform: {low: 40.0, high: 60.0}}
    disturbance.scale:      {uniform: {low: 0.5, high: 1.5}}
    uncertainty.CL:         {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
    uncertainty.CD:         {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
    uncertainty.Cm:         {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
    uncertainty.CL_de:      {normal: {mean: 1.0, std: 0.1, low: 0.7, high: 1.3}}
    uncertainty.Cm_de:      {normal: {mean: 1.0, std: 0.1, low: 0.7, high: 1.3}}
    initial.dV:             {uniform: {low: -0.3, high: 0.3}}
    initial.dh:             {uniform: {low: -5.0, high: 5.0}}

validation:                   # held out: the same dispersions, other draws
  samples: 200
  seed: 2
  jsbsim_samples: 10          # the first 10 held-out samples x 5 cases x (baseline, tuned) on JSBSim
