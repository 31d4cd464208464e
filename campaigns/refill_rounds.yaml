description: >
  The control step's kernels and a generation's time at the paper's phototaxis batch (10 repeats x 30 members x
  5 episodes of 60 s, acceptance "dominates") under the levers not yet measured on a GPU: PDE's refill rounds bred
  and scored 2 or 4 to a rollout (optimiser.refill_rounds_per_call), alone and with 10 generations a device call,
  each checked bit for bit against the baseline; then the same with the noise of each block of 15 control steps
  drawn ahead of it (env.sim.noise_block 16), its kernels counted again. The command buffers and the unrolled
  episode loop were measured on 2026-12-24 (benchmarks/levers_h200.json) and are left out. Commit each step's JSON
  into benchmarks/ as refill_rounds_DEVICE.json and noise_block16_DEVICE.json.
steps:
  - name: levers
    levers: configs/phototaxis.yaml
    args: [--budget-s, "170", --unrolls, "1", --command-buffers, "", --rounds, "1,2,4"]
  - name: noise_block16
    levers: configs/phototaxis.yaml
    args: [--budget-s, "60", --unrolls, "1", --ks, "1", --command-buffers, "", --rounds, "1,4",
           --set, env.sim.noise_block=16]
