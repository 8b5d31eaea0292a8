# yaml-language-server: $schema=schemas/campaign.json
# Monte Carlo campaign of the strict funnel (issue 13, docs/ftc.md): does the fault-tolerant
# SMC+PPC keep e1 and e2 inside +-mu(t) at every step under dispersed faults on both
# actuators (up to the Table 4 sizes), aerodynamic uncertainty and disturbance scale? Each
# sample flies the six arms of campaign-strict-arms.yaml on the same draws.
#
#   mfv-jsb campaign scenarios/campaign-strict.yaml --workers 2                    # 1000 samples, reduced
#   mfv-jsb campaign scenarios/campaign-strict.yaml --plant jsbsim --max-samples 400 \
#       --out runs/jsbsim --workers 2            # the first 400 samples (same draws) on JSBSim
#
# Measured (docs/ftc.md): smc_ppc_ftc strict 1000/1000 (Wilson [99.6, 100] %) reduced,
# 400/400 ([99.0, 100] %) on JSBSim; the paper's controllers 5-20 %.
#
# Target: smc_ppc_ftc_strict inside +-mu on both channels in >= 99 % of the samples on each
# plant (Wilson 95 % interval in summary.md). Fields are explained in campaign-example.yaml.
campaign:
  name: campaign-strict
  description: strict funnel under dispersed faults on both actuators and model uncertainty

base: campaign-strict-arms.yaml
plant: reduced
samples: 1000
seed: 13

dispersions:
  # Faults (Eqs. 7-8) on both actuators, up to Table 4's sizes: LOE down to 0.75 (cases 5),
  # bias amplitude up to 0.07 rad / 0.7 (case 4), any onset during the mission.
  elevator.lambda:           {uniform: {low: 0.75, high: 1.0}}
  elevator.t_loe_s:          {uniform: {low: 10.0, high: 110.0}}
  elevator.bias.amplitude:   {uniform: {low: 0.0, high: 0.07}}     # rad
  elevator.bias.omega_rad_s: {uniform: {low: 0.005, high: 0.05}}
  elevator.t_bias_s:         {uniform: {low: 10.0, high: 110.0}}
  throttle.lambda:           {uniform: {low: 0.75, high: 1.0}}
  throttle.t_loe_s:          {uniform: {low: 10.0, high: 110.0}}
  throttle.bias.amplitude:   {uniform: {low: 0.0, high: 0.7}}      # throttle fraction
  throttle.bias.omega_rad_s: {uniform: {low: 0.005, high: 0.05}}
  throttle.t_bias_s:         {uniform: {low: 10.0, high: 110.0}}
  # Composite disturbances d1, d2 (paper form) scaled.
  disturbance.scale:         {uniform: {low: 0.0, high: 2.0}}
  # Plant aerodynamic uncertainty +-10 % (the controllers' design model stays nominal).
  uncertainty.CL:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.CD:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.Cm:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.Cm_de:         {uniform: {low: 0.9, high: 1.1}}
