# yaml-language-server: $schema=schemas/campaign.json
# The plain-Python PID of docs/examples as a campaign arm beside SMC+PPC: dispersed case-2
# faults and model uncertainty on the reduced plant (the PID flies the Python loop, SMC+PPC the
# compiled batch).
#
#   mfv-jsb campaign scenarios/campaign-own-controller.yaml --workers 2
campaign:
  name: campaign-own-controller
  description: the docs/examples PID and SMC+PPC under dispersed case-2 faults, reduced plant

base: example-own-controller.yaml
plant: reduced
samples: 40
seed: 11

dispersions:
  elevator.lambda:          {uniform: {low: 0.6, high: 1.0}}
  elevator.t_loe_s:         {uniform: {low: 20.0, high: 40.0}}
  elevator.bias.amplitude:  {normal: {mean: 0.05, std: 0.01, low: 0.0, high: 0.08}}    # rad
  throttle.bias.amplitude:  {normal: {mean: 0.5, std: 0.05, low: 0.35, high: 0.6}}     # throttle fraction
  disturbance.scale:        {uniform: {low: 0.5, high: 1.5}}
  uncertainty.CL:           {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  uncertainty.Cm_de:        {normal: {mean: 1.0, std: 0.1, low: 0.7, high: 1.3}}
