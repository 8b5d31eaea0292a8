# Example study: every field, with its unit and default. It loads (tests/test_scenario.py).
#
# One file = one study: shared settings under `defaults`, and a list of `runs` that each may
# override any of them. A run's setting is merged over the default key by key (recursively for
# mappings), except `faults` and `envelope`, which are replaced whole. Units: SI and radians
# unless a field's name says otherwise (_deg, _s, _rad_s). `.inf` means "never" where allowed.
# Fields marked (required) have no default. Write 1e-5 or 1.0e-5; both are numbers.
# `mfv-jsb list` shows the controllers' presets.

study:
  name: example                  # (required) letters, digits, . _ - : names the output folder
  description: every field, with units and defaults   # default ""

seed: 0                          # int >= 0, default 0: seed of anything random in the study

defaults:
  plant: jsbsim                  # jsbsim (6-DOF JSBSim) | reduced (the paper's Eq. 1); default jsbsim
  controller: smc_ppc            # (required, here or per run) smc_ppc | smc | smc_rl
  preset: paper-scenario2        # default paper-scenario2 (Table 5; every controller has it).
                                 # smc_ppc also: paper-scenario1, strict
                                 # or a preset file ending .yaml/.yml, relative to this file,
                                 # e.g. runs/tune-smc-ppc-strict/tuned.yaml from `mfv-jsb tune`:
                                 #   {controller, base: a preset name, description, gains: {...}}

  # Optional overrides of single controller parameters; omitted ones keep the preset's.
  # Every gain must be > 0. The keys depend on the controller:
  #   smc_ppc: c1, c2, k1 [1/s], k2 [1/s], eta1 [deg/s^2], eta2 [m/s^2], w1, w2, attitude, velocity
  #            (attitude / velocity: the PPC envelopes, same keys as `envelope` below)
  #   smc:     c1 [1/s], c2, k1 [rad/s^2], k2, w1, w2
  #   smc_rl:  c1, c2, rho1, rho2 (the paper's epsilon_1, epsilon_2), k1 [1/s], k2 [1/s], w1, w2
  # and all three: guidance (the altitude-to-pitch law, Eq. 16, and its command filter).
  # Gains given here apply to every run that inherits them, whatever its controller.
  gains:
    c1: 12.0
    guidance:
      k_p: 0.018                 # [rad/m] >= 0 (preset's)
      k_i: 1.0e-5                # [rad/(m s)] >= 0 (preset's)
      theta_e_deg: 2.0           # [deg] pitch bias, default 2
      wn: 4.0                    # [rad/s] > 0, command-filter natural frequency, default 4
      zeta: 1.0                  # [-] > 0, command-filter damping, default 1
      integral_limit: 5000.0     # [m s] > 0, anti-windup clamp of the altitude-error integral, default 5000

  # The envelopes logged as mu1, mu2 and judged by the metrics. Either an smc_ppc preset name
  # (its envelopes) or explicit values. Required for smc and smc_rl; an smc_ppc run uses its own
  # (gains.attitude / gains.velocity) and an envelope given for it must equal them.
  envelope:
    attitude:                    # e1 = theta - theta_d, in degrees (paper Eqs. 17-19)
      mu0_deg: 4.58              # [deg] mu1(0) > mu_inf_deg
      mu_inf_deg: 0.57           # [deg] > 0
      kappa: 0.1                 # [1/s] > 0, convergence rate
      delta_lo: 100.0            # [-] > 0, guaranteed band: -delta_lo mu < e < delta_hi mu
      delta_hi: 99.95            # [-] > 0
    velocity:                    # e2 = V - V_d, in m/s
      mu0: 0.5                   # [m/s] > mu_inf
      mu_inf: 0.084              # [m/s] > 0
      kappa: 0.4                 # [1/s] > 0
      delta_lo: 100.0            # [-] > 0
      delta_hi: 100.1            # [-] > 0

  # Actuator faults u = lambda v + r u*(t) (Eqs. 7-8). Default: healthy. Either a Table 4 case:
  #   faults: {case: 2, t_loe_s: 30.0, t_bias_s: 50.0}    # case 1-5; onsets default 30 s, 50 s
  # or explicit per actuator (each omitted actuator is healthy):
  faults:
    elevator:
      lambda: 0.8                # [-] in [0, 1], remaining effectiveness; default 1
      t_loe_s: 30.0              # [s] >= 0 (.inf = never), onset of the loss; default 0
      bias:                      # default null (no bias)
        shape: cos               # cos | sin | const; default cos
        amplitude: 0.05          # elevator: [rad]; throttle: [-] fraction; default 0
        omega_rad_s: 0.01        # [rad/s], ignored for const; default 0
        phase_rad: 0.0           # [rad]; default 0
      t_bias_s: 50.0             # [s] >= 0 (.inf = never), onset of the bias; default 0
    throttle:
      lambda: 1.0
      t_loe_s: 30.0
      bias: {shape: cos, amplitude: 0.5, omega_rad_s: 0.01, phase_rad: 0.0}
      t_bias_s: 50.0

  limits:                        # physical limits, applied after the fault
    de_min_deg: -20.0            # [deg] < de_max_deg; default -20
    de_max_deg: 20.0             # [deg]; default 20
    throttle_min: 0.0            # [-] < throttle_max; default 0
    throttle_max: 1.0            # [-]; default 1

  disturbance:                   # d1 = scale A1 e^(-a1 t) cos(w1 t), d2 = scale A2 e^(-a2 t) sin(w2 t)
    kind: paper                  # paper | none (d1 = d2 = 0); default paper
    scale: 1.0                   # [-] >= 0; default 1
    d1_amplitude: 0.05           # [rad/s^2] on theta''; default 0.05
    d1_decay_per_s: 0.01         # [1/s] >= 0; default 0.01
    d1_omega_rad_s: 0.1          # [rad/s]; default 0.1
    d2_amplitude: 0.05           # [m/s^2] on V'; default 0.05
    d2_decay_per_s: 0.02         # [1/s] >= 0; default 0.02
    d2_omega_rad_s: 0.1          # [rad/s]; default 0.1

  morphing:                      # span deformation xi(t) in [0, 1]
    kind: linear                 # linear | smooth (C1 smoothstep) | retraction | hold; default linear
    t_start_s: 10.0              # [s] ramp start; default 10
    t_end_s: 60.0                # [s] ramp end, > t_start_s (ignored for hold); default 60
    xi_start: 0.0                # [-] in [0, 1] or null = the kind's default (retraction: 1, else 0)
    xi_end: 1.0                  # [-] in [0, 1] or null = the kind's default (retraction: 0, hold: xi_start, else 1)

  # One wing half's morphing actuator fault (JSBSim only: the run is then asymmetric and the
  # reduced plant refuses it). Default: none. For example:
  #   morphing_fault:
  #     side: left                 # left | right
  #     kind: stuck                # stuck (holds its xi) | slow | runaway
  #     t_onset_s: 30.0            # [s] >= 0, .inf = never; default 30
  #     rate_ratio: 0.5            # slow: the half's rate / the schedule's, in (0, 1); default 0.5
  #     rate_per_s: 0.05           # runaway: [1/s] > 0; default 0.05
  #     limit: 1.0                 # runaway: the xi it runs to, in [0, 1]; default 1
  lateral: auto                  # auto (default: the lateral law when the run is asymmetric) | none
                                 # (ailerons and rudder at 0) | gains over the default law, e.g.
                                 # {phi_cmd_deg: 0, k_phi: 1.33, k_p: 0.17, k_i: 1.33, k_r: 0.75,
                                 #  k_beta: 0.50, k_ib: 0.21, da_max_deg: 20, dr_max_deg: 25}
                                 # (docs/lateral.md; a mapping flies the law on a symmetric run too)

  references:
    speed:                       # V_d = V0, then a ramp of dV over (t_start_s, t_end_s]
      V0: 50.0                   # [m/s] > 0; default 50
      dV: 0.0                    # [m/s]; default 0 (constant)
      t_start_s: .inf            # [s] >= 0, .inf = never; default .inf
      t_end_s: .inf              # [s] >= t_start_s (equal: a step); default .inf
    altitude:                    # h_d = h0, climb at climb_rate over (t_climb_start_s, t_climb_end_s], hold
      h0: 3000.0                 # [m]; default 3000
      t_climb_start_s: 10.0      # [s] >= 0, .inf = never; default 10
      t_climb_end_s: 60.0        # [s] >= t_climb_start_s; default 60
      climb_rate: 3.0            # [m/s]; default 3

  time:
    duration_s: 140.0            # [s] > 0 and >= dt_control_s; default 140
    dt_plant_s: 0.01             # [s] > 0, plant integration step; default 0.01
    dt_control_s: 0.01           # [s] > 0, an integer multiple of dt_plant_s; default 0.01

  breach_rule: stop              # stop (end the run) | saturate (fly on, record the breach); default stop
  log_every: 1                   # int >= 1: log every n-th control step; default 1. The metrics
                                 # (and campaign rows) are over the logged steps.
  speed_limits:                  # the run stops if V leaves [V_min, V_max]
    V_min: 20.0                  # [m/s] > 0, < V_max; default 20
    V_max: 90.0                  # [m/s]; default 90

  # Model uncertainty of the PLANT (both JSBSim and the reduced model honour it; the
  # controller's design model stays nominal): factors > 0 on the aerodynamic terms, default 1.
  uncertainty: {CL: 1.0, CD: 1.0, Cm: 1.0, CL_de: 1.0, CD_de: 1.0, Cm_de: 1.0}

  initial:                       # start off the references (the trim is at V0 + dV, h0 + dh)
    dV: 0.0                      # [m/s], default 0
    dh: 0.0                      # [m], default 0

  realism:                       # plant realism (docs/realism.md); not yet flown by the loop
    profile: ideal               # ideal (default: every effect off) | realistic (every effect on)
    # Any effect below overrides the profile key by key, e.g. the realistic profile without gusts:
    #   profile: realistic
    #   gust: {enabled: false}
    #   actuators: {elevator: {time_constant_s: 0.05, rate_limit_deg_s: 60, min_deg: -20, max_deg: 20}}
    #   engine: {time_constant_s: 0.5}
    #   sensors: {q: {noise_std_dps: 0.03, bias_dps: 0.05, time_constant_s: 0, delay_s: 0.01, quantum_dps: 0.0076}}
    #     channels V, alpha (_deg), theta (_deg), q (_dps), h, and the actuator positions the
    #     controller reads as prev.de (de: _deg) and prev.throttle (throttle)
    #   turbulence: {model: dryden, probability_of_exceedance: 0.01, wind20_mps: 7.7, scale: 1.0}
    #   mass: {panel_mass_kg: 30}
    #   span: {enabled: true}

runs:                            # (required) non-empty list; names unique
  - name: smc_ppc                # (required) letters, digits, . _ - : names the run's output folder
  - name: smc_ppc_reduced
    plant: reduced
    gains: {attitude: {mu_inf_deg: 0.5}}
    envelope: {attitude: {mu0_deg: 4.58, mu_inf_deg: 0.5, kappa: 0.1, delta_lo: 100.0, delta_hi: 99.95},
               velocity: {mu0: 0.5, mu_inf: 0.084, kappa: 0.4, delta_lo: 100.0, delta_hi: 100.1}}
  - name: smc_case3
    controller: smc
    gains: {c1: 0.8, guidance: {k_p: 0.004}}   # back to the smc preset's values
    faults: {case: 3}
    time: {duration_s: 60.0}     # the other time fields come from defaults
