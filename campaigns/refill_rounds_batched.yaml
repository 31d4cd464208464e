description: >
  PDE's refill rounds scored in one rollout with every leaf of the rollout batched over the rounds
  (pde.breeding.scored_rounds: the robot's evaluator puts the rounds in its batch as it does members, instead of a vmap
  over them that leaves the worlds and settings unbatched), at the paper's phototaxis batch (10 repeats x 30 members
  x 5 episodes of 60 s, acceptance "dominates"): 4 rounds a rollout, one generation a device call, checked bit for
  bit against one round a rollout over 12 generations (the vmapped form drifted within 11). The vmapped form of 2026-12-24
  (benchmarks/refill_rounds_h200.json) was 2.2 times faster at 4 rounds but not bit for bit the same on the GPU.
  Commit the JSON into benchmarks/ as refill_rounds_batched_DEVICE.json.
steps:
  - name: levers
    levers: configs/phototaxis.yaml
    args: [--budget-s, "100", --unrolls, "1", --ks, "1", --command-buffers, "", --rounds, "1,4", --generations, "12"]
