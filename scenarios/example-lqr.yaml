# yaml-language-server: $schema=schemas/scenario.json
# A classical design beside SMC+PPC: docs/examples/lqr_schedule.py, an LQR with integral action
# designed with python-control on the reduced model's linearisations and gain-scheduled over xi,
# under the paper's Scenario 2 faults (Table 4 case 2) and disturbance, on both plants:
#   pip install 'mfv-jsb[control]'                                   # python-control
#   mfv-jsb run scenarios/example-lqr.yaml --plant both
# A controller named by a file path RUNS THAT CODE, as any plugin does: only fly scenario files
# you trust. The path is relative to this file's folder.
study:
  name: example-lqr
  description: a gain-scheduled LQR (python-control, docs/examples) beside SMC+PPC, fault case 2

defaults:
  plant: jsbsim
  envelope: paper-scenario2      # the LQR is judged by the SMC+PPC paper-scenario2 envelopes
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}

runs:
  - name: lqr
    controller: ../docs/examples/lqr_schedule.py:ScheduledLQR
    preset: default
  - name: smc_ppc
    controller: smc_ppc
    preset: paper-scenario2
