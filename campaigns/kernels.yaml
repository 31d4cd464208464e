description: >
  The control step's kernels named one by one on the GPU (levers' `control_step_kernels.named`: each kernel's
  stage, operation and traced name), at the paper's phototaxis batch and today's defaults, with one generation's
  time as the baseline of a change that cuts them. The material for fusing the step's kernels outside MJX's
  collision (benchmarks/NOTES.md). Commit its JSON into benchmarks/ as kernels_DEVICE.json.
steps:
  - name: kernels
    levers: configs/phototaxis.yaml
    args: [--budget-s, "60", --unrolls, "1", --ks, "1", --command-buffers, "", --rounds, "4"]
