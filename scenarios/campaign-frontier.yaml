# yaml-language-server: $schema=schemas/campaign.json
# The base cases of the shipped frontiers: frontier-arms.yaml under campaign-strict-realistic's
# fault, disturbance and aerodynamic dispersions (the realism intensities are the frontier's axes,
# the noise and turbulence realisations each sample's seed).
campaign:
  name: campaign-frontier
  description: base cases of frontier-speed.yaml and frontier-pitch.yaml

base: frontier-arms.yaml
plant: reduced
samples: 100
seed: 22

dispersions:
  elevator.lambda:           {uniform: {low: 0.75, high: 1.0}}
  elevator.t_loe_s:          {uniform: {low: 10.0, high: 50.0}}
  elevator.bias.amplitude:   {uniform: {low: 0.0, high: 0.07}}     # rad
  elevator.bias.omega_rad_s: {uniform: {low: 0.005, high: 0.05}}
  elevator.t_bias_s:         {uniform: {low: 10.0, high: 50.0}}
  throttle.lambda:           {uniform: {low: 0.75, high: 1.0}}
  throttle.t_loe_s:          {uniform: {low: 10.0, high: 50.0}}
  throttle.bias.amplitude:   {uniform: {low: 0.0, high: 0.7}}      # throttle fraction
  throttle.bias.omega_rad_s: {uniform: {low: 0.005, high: 0.05}}
  throttle.t_bias_s:         {uniform: {low: 10.0, high: 50.0}}
  disturbance.scale:         {uniform: {low: 0.0, high: 2.0}}
  uncertainty.CL:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.CD:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.Cm:            {uniform: {low: 0.9, high: 1.1}}
  uncertainty.Cm_de:         {uniform: {low: 0.9, high: 1.1}}
