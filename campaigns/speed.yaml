description: >
  The speed figures: the paper command (both experiments at the paper's settings) with an empty compilation cache,
  then again with the programs it cached; then the throughput benchmark (MJX against the same JAX program on
  XLA:CPU and the CPU version, MuJoCo C on every core) at batches 300 to 100 000. One program at a time, so each
  time is its own.
steps:
  - name: paper_cold
    paper: configs
    cache: cold
  - name: paper_cached
    paper: configs
    cache: paper_cold
  - name: bench
    bench: [300, 3000, 30000, 100000]
    args: [--cpu-batches, "300,3000", --cpu-max-steps, "1e6"]
