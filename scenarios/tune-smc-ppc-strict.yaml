# yaml-language-server: $schema=schemas/tune.json
# Tune SMC+PPC's `strict` preset (delta ~ 1: the guaranteed band is the plotted band +-mu) for the
# strict funnel over Table 4-like dispersions, on the batched reduced model; validated on held-out
# samples on the reduced plant and on a JSBSim subset.
#
#   mfv-jsb tune scenarios/tune-smc-ppc-strict.yaml --workers 2     # -> runs/tune-smc-ppc-strict/
#   mfv-jsb tune scenarios/tune-smc-ppc-strict.yaml --resume --generations 40   # continue to 40
#
# Known before tuning: with `strict`, the speed error leaves +-mu2 at 13.6 s in every case: the
# throttle saturates (12.3 s) as the guidance pitches up into the 3 m/s climb. The search covers
# the velocity-channel gains, the attitude gains and the altitude guidance (Eq. 16 gains and its
# command filter); the envelopes themselves are not tunable (they are what the runs are judged by).
tune:
  name: tune-smc-ppc-strict
  description: SMC+PPC strict preset, tuned for the strict funnel under Table 4 cases with dispersions

controller: smc_ppc
preset: strict
scenario: tune-smc-ppc-strict-cases.yaml     # five runs: Table 4 cases 1-5, breaches flown through

gains:                                       # unit-cube bounds; log where the gain spans decades
  c1:             {low: 4.0,   high: 30.0,  scale: log}    # attitude surface, Eq. 23
  k1:             {low: 5.0,   high: 50.0,  scale: log}    # attitude reaching gain [1/s]
  c2:             {low: 0.05,  high: 2.0,   scale: log}    # velocity surface, Eq. 39
  k2:             {low: 1.0,   high: 50.0,  scale: log}    # velocity reaching gain [1/s]
  eta2:           {low: 0.01,  high: 1.0,   scale: log}    # velocity switching gain [m/s^2]
  w2:             {low: 0.05,  high: 1.0,   scale: log}    # velocity boundary layer
  guidance.k_p:   {low: 0.003, high: 0.03,  scale: log}    # altitude -> pitch [rad/m], Eq. 16
  guidance.k_i:   {low: 1.0e-6, high: 1.0e-4, scale: log}  # [rad/(m s)]
  guidance.wn:    {low: 0.5,   high: 8.0,   scale: log}    # command filter [rad/s]
  guidance.zeta:  {low: 0.5,   high: 2.0}                  # command filter damping

objective:                                   # J = sum of weight x term; lexicographic in effect
  noncompliant: 1000          # fraction of runs leaving +-mu on either channel (first)
  outside_time: 100           # fraction of the run spent outside (graded progress towards it)
  max_abs_h_err: 0.5          # m: keeps the altitude tracked (a lazy guidance would ease the funnel)
  rms_e2: 1                   # m/s
  rms_e1_deg: 1               # deg

optimizer: {method: cma-es, population: 12, generations: 30, sigma0: 0.25}
seed: 14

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
