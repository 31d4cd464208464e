description: >
  The control step's kernels and a generation's time at the paper's phototaxis batch (10 repeats x 30 members x
  5 episodes of 60 s) under each host-round-trip lever: the baseline, 10 generations per device call, XLA's command
  buffers with WHILE and CONDITIONAL commands (CUDA graphs over the loop body), then the episode loop unrolled 2, 4
  and 8, each checked bit for bit against the baseline. Commit levers.json and its child's file into benchmarks/.
steps:
  - name: levers
    levers: configs/phototaxis.yaml
    args: [--budget-s, "200"]
