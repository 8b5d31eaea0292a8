# yaml-language-server: $schema=schemas/scenario.json
# Bring your own controller: docs/examples/pitch_speed_pid.py (plain Python, outside the
# package) flies beside SMC+PPC under the paper's Scenario 2 faults:
#   mfv-jsb run scenarios/example-own-controller.yaml --plant both     # JSBSim and reduced model
# A controller named by a file path (or module:Class) RUNS THAT CODE, as any plugin does:
# only fly scenario files you trust. The path is relative to this file's folder.
study:
  name: example-own-controller
  description: a plain-Python PID (docs/examples) beside SMC+PPC, fault case 2, both plants

defaults:
  plant: jsbsim
  envelope: paper-scenario2      # the PID is judged by the SMC+PPC paper-scenario2 envelopes
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 10.0, t_end_s: 60.0}
  time: {duration_s: 140.0, dt_plant_s: 0.01, dt_control_s: 0.01}

runs:
  - name: pid
    controller: ../docs/examples/pitch_speed_pid.py:PitchSpeedPID
    preset: default
  - name: smc_ppc
    controller: smc_ppc
    preset: paper-scenario2
