# yaml-language-server: $schema=schemas/campaign.json
# Monte Carlo campaign over the paper's Scenario 2 comparison (SMC, SMC-RL, SMC+PPC under fault
# case 2) on the reduced plant: 1000 samples of dispersed fault onsets, effectiveness losses,
# bias amplitudes and frequencies, disturbance scale, aerodynamic uncertainty and initial
# offsets. Each sample flies all three controllers (the "arms") on the same draws.
#
#   mfv-jsb campaign scenarios/campaign-scenario2.yaml --workers 2    # -> runs/campaign-scenario2/
#   mfv-jsb rerun runs/campaign-scenario2 17                          # sample 17 in full detail
#
# Fields are explained in campaign-example.yaml; units are SI and radians unless a name says
# otherwise. Nominal values (scenario2.yaml, Table 4 case 2): elevator lambda 0.8 from 30 s,
# biases 0.05 cos(0.01 t) rad (elevator) and 0.5 cos(0.01 t) (throttle) from 50 s.
campaign:
  name: campaign-scenario2
  description: Scenario 2 controllers under dispersed case-2 faults and model uncertainty, reduced plant

base: scenario2.yaml
plant: reduced
samples: 1000
seed: 2025

dispersions:
  # Faults (Eqs. 7-8): onsets [s], remaining effectiveness, bias amplitude and frequency.
  elevator.lambda:          {uniform: {low: 0.6, high: 1.0}}
  elevator.t_loe_s:         {uniform: {low: 20.0, high: 40.0}}
  elevator.t_bias_s:        {uniform: {low: 40.0, high: 60.0}}
  elevator.bias.amplitude:  {normal: {mean: 0.05, std: 0.01, low: 0.0, high: 0.08}}    # rad
  elevator.bias.omega_rad_s: {uniform: {low: 0.005, high: 0.05}}
  throttle.lambda:          {uniform: {low: 0.8, high: 1.0}}
  throttle.t_bias_s:        {uniform: {low: 40.0, high: 60.0}}
  throttle.bias.amplitude:  {normal: {mean: 0.5, std: 0.05, low: 0.35, high: 0.6}}     # throttle fraction
  # Composite disturbances d1, d2 (paper form) scaled.
  disturbance.scale:        {uniform: {low: 0.5, high: 1.5}}
  # Plant uncertainty: factors on the tables' terms (the controllers' design model stays nominal).
  uncertainty.CL:           {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  uncertainty.CD:           {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  uncertainty.Cm:           {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  uncertainty.CL_de:        {normal: {mean: 1.0, std: 0.1, low: 0.7, high: 1.3}}
  uncertainty.Cm_de:        {normal: {mean: 1.0, std: 0.1, low: 0.7, high: 1.3}}
  # Initial state off the references: speed [m/s] (mu2(0) = 0.5 m/s) and altitude [m].
  initial.dV:               {uniform: {low: -0.3, high: 0.3}}
  initial.dh:               {uniform: {low: -5.0, high: 5.0}}
