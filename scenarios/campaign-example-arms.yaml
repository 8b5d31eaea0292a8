# yaml-language-server: $schema=schemas/scenario.json
# The arms of campaign-example.yaml: SMC+PPC and SMC under fault case 2, 100 s.
study:
  name: campaign-example-arms
  description: base study of campaign-example.yaml

defaults:
  plant: reduced
  preset: paper-scenario2
  envelope: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  time: {duration_s: 100.0}

runs:
  - name: smc_ppc
    controller: smc_ppc
  - name: smc
    controller: smc
