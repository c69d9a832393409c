# python scripts/results_report.py runs_root=RUNS out=docs/results/learning
# RUNS: the folder holding the run folders named below (each trained by the command in
# docs/results/learning/README.md); a row whose runs are missing is left out, with a warning.
runs_root: ???
out: docs/results/learning
title: "Agents that drive: the recipe, the paper's settings, and the comparison"
notes: ""
protocol:
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "State TD3 (recipe, control)": [state_s0, state_s1, state_s2]
  "Encoded TD3 (recipe), lane reward": [encoded_s0, encoded_s1, encoded_s2]
  "Encoded TD3 (recipe), tile penalty": [encoded_tile_s0, encoded_tile_s1, encoded_tile_s2]
  "Encoded TD3 (paper settings), lane reward": [paper_encoded_s0, paper_encoded_s1, paper_encoded_s2]
  "Raw CNN TD3 (recipe), lane reward": [pixels_s0, pixels_s1, pixels_s2]
  "Raw CNN TD3 (recipe), tile penalty": [pixels_tile_s0, pixels_tile_s1, pixels_tile_s2]
  "Raw CNN TD3 (paper settings), lane reward": [paper_pixels_s0, paper_pixels_s1, paper_pixels_s2]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 10
  rows: ["State TD3 (recipe, control)", "Encoded TD3 (recipe), lane reward", "Raw CNN TD3 (recipe), lane reward"]
gifs: true
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
