# yaml-language-server: $schema=schemas/campaign.json
# A small Monte Carlo campaign, every field commented. Run it with
#   mfv-jsb campaign scenarios/campaign-example.yaml            # local processes, one per core
#   mfv-jsb campaign scenarios/campaign-example.yaml --plant jsbsim --workers 2
#   mfv-jsb campaign scenarios/campaign-example.yaml --scheduler tcp://host:8786   # Dask cluster
# A bad field is refused with one line naming the file, the field and the line (exit code 2).

campaign:
  name: campaign-example           # output folder: OUT/campaign-example/ (letters, digits, . _ -)
  description: SMC+PPC and SMC under a dispersed elevator fault and lift uncertainty

base: campaign-example-arms.yaml          # a scenario file, relative to this file; each run is an "arm"
plant: reduced                     # optional: override every arm's plant (reduced | jsbsim);
                                   # --plant on the command line overrides this in turn
samples: 50                        # number of samples; each flies every arm
seed: 7                            # master seed: sample i's draws depend on (seed, i, parameter) only
# chunk: 10                        # optional: samples per task (default: ~4 tasks per worker, <= 50)

# Parameter -> distribution. Forms:
#   a plain number                          fixed for every sample
#   {uniform: {low: a, high: b}}            uniform on [a, b)
#   {normal: {mean: m, std: s, low: a, high: b}}   normal, clipped to [a, b] (low/high optional,
#                                           required where the parameter has a bound)
#   {choice: {values: [x, y, ...]}}         one of the values, equally likely
# Parameters (mfv_jsb.campaign.spec.PARAMETERS):
#   elevator.lambda, throttle.lambda                 remaining effectiveness after the onset, [0, 1]
#   elevator.t_loe_s, throttle.t_loe_s               loss-of-effectiveness onset [s]
#   elevator.t_bias_s, throttle.t_bias_s             bias onset [s]
#   elevator.bias.amplitude, throttle.bias.amplitude bias amplitude [rad] / [throttle fraction]
#   elevator.bias.omega_rad_s, throttle.bias.omega_rad_s   bias angular frequency [rad/s]
#   disturbance.scale                                factor on the composite disturbances, >= 0
#   uncertainty.CL, .CD, .Cm, .CL_de, .CD_de, .Cm_de factor on the plant's aerodynamic term, > 0
#   initial.dV, initial.dh                           initial speed [m/s] / altitude [m] minus the reference's
#   morphing_fault.t_onset_s, .rate_ratio, .rate_per_s, .limit   one half's morphing fault (every base
#                                           run must have a morphing_fault; docs/lateral.md)
#   realism.turbulence.scale, realism.sensors.noise_scale   factors on the turbulence intensity / every
#                                           sensor channel's noise_std, >= 0 (the base study needs that effect on)
#   realism.sensors.V.bias [m/s], realism.gust.amplitude_mps [m/s], realism.gust.t_start_s [s],
#   realism.engine.time_constant_s [s]       (each sample's noise and turbulence: the sample's own seed)
dispersions:
  elevator.lambda:   {uniform: {low: 0.5, high: 1.0}}
  elevator.t_loe_s:  {choice: {values: [20.0, 30.0, 40.0]}}
  uncertainty.CL:    {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  disturbance.scale: 1.0
