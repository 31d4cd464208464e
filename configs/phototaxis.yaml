# Phototaxis at the paper's settings (Chin & Teo 2008, Table 1 and Section IV.A): a static lamp at one corner (in
# the top-right corner itself), the robot placed randomly, 8 light sensors in, 10 repeats x 100 generations x 30
# members x 60 s, noise on.
# Success: within 0.15 m of the lamp (a choice: the paper does not define it). The paper ran robustness tests for
# RF-localization only; we run them here too (start poses, the same two obstacles, the moving lamp).
name: phototaxis
# Held out: model choices are made on seeds 0-999 (results/ablation/notes.md); 2000-5009 held out the earlier
# defaults and were then mined for hypotheses, so today's figures come from 6000 on, used by nothing before.
seed: 6000
env:
  controller:
    num_hidden: 15
  task:
    behaviour: phototaxis
    success_radius: 0.15
  arena:
    start: random
    source: [TR_CORNER]
    obstacles:
      - {center: [-0.1, -0.15], half_size: [0.12, 0.025]}
      - {center: [0.2, -0.3], half_size: [0.025, 0.1]}
  sensors:
    # Choice (results/ablation.md, the acceptance study: 50 paired selection repeats): a 1/d lamp at intensity
    # 0.05 (saturating the light table 0.25 m away), adopted with PDE's acceptance; the paper gives neither.
    light_attenuation: [0.0, 1.0, 0.0]
    light_intensity: 0.05
  sim:
    episode_s: 60.0
    noise: true
optimiser:
  algorithm: pde
  generations: 100
  population: 30
  repeats: 10
  params:  # the algorithm's own (pde.PDEParams): Table 1
    crossover_rate: 0.7
    mutation_rate: 0.01
    # Section III: a child replaces "only if it is better [25]"; Abbass (2001): placed only if it dominates its main
    # parent, bred again until the population is full (results/ablation.md, the acceptance study)
    acceptance: dominates
  # Choice (results/ablation/earlier.md): each member scored over 5 random starts, fresh every generation. The paper
  # scores one simulation; from a single random start the score is mostly the start's luck.
  episodes_per_evaluation: 5
  start_sampling: episode
evaluation:
  test_trials: 3
  robustness_trials: 10
  robustness: [start_positions, obstacles, moving_source]
