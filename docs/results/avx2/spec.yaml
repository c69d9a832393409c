# The report spec of docs/results/avx2/README.md: which runs make each row and how they are evaluated.
#   duckdrive results spec=docs/results/avx2/spec.yaml runs_root=RUNS
# Prose lives in the .md files it names beside it; tables and figures are generated.
title: "The recipe on another CPU: the state, encoded and raw-CNN rows retrained on an AVX2 machine"
notes: notes.md
protocol:  # the protocol of docs/results/learning/spec.yaml
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "State TD3 (recipe, control)": [state_s0, state_s1, state_s2]
  "Encoded TD3 (recipe), lane reward": [encoded_s0, encoded_s1, encoded_s2]
  "Encoded TD3 (recipe), tile penalty": [encoded_tile_s0, encoded_tile_s1, encoded_tile_s2]
  "Encoded TD3 (paper settings), lane reward": [paper_encoded_s0, paper_encoded_s1, paper_encoded_s2]
  "Encoded TD3 (paper settings), tile penalty": [paper_encoded_tile_s0, paper_encoded_tile_s1, paper_encoded_tile_s2]
  "Encoded TD3 (paper settings, pre-tanh penalty 1.0), lane reward": [paper_encoded_pp1_s0, paper_encoded_pp1_s1, paper_encoded_pp1_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 1.0), tile penalty": [encoded_tile_pp1_s0, encoded_tile_pp1_s1, encoded_tile_pp1_s2,
                                                                encoded_tile_pp1_s3, encoded_tile_pp1_s4]
  "Encoded TD3 (recipe, pre-tanh penalty 1.0), lane reward": [encoded_pp1_s0, encoded_pp1_s1, encoded_pp1_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 3.0), tile penalty": [encoded_tile_pp3_s0, encoded_tile_pp3_s1, encoded_tile_pp3_s2]
  "Encoded TD3 (recipe, pre-tanh penalty 0.3), tile penalty": [encoded_tile_pp03_s0, encoded_tile_pp03_s1, encoded_tile_pp03_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), lane reward": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), lane reward, first 20,000 steps": [pixels_drq20k_s0, pixels_drq20k_s1,
                                                                                       pixels_drq20k_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0), tile penalty": [pixels_drq_tile_pp1_s0, pixels_drq_tile_pp1_s1]
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward": [encoded_free_s0, encoded_free_s1, encoded_free_s2]
  "State TD3 (recipe, control), rerun on a fresh machine": [state_r2_s0, state_r2_s1, state_r2_s2]
  "Encoded TD3 (recipe), lane reward, rerun on a fresh machine": [encoded_ae2_s0, encoded_ae2_s1, encoded_ae2_s2]
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward, rerun on a fresh machine": [encoded_ae2_free_s0,
      encoded_ae2_free_s1, encoded_ae2_free_s2]
  "Encoded TD3 (recipe, PD expert warm-up), lane reward": [encoded_ae2_exp_s0, encoded_ae2_exp_s1, encoded_ae2_exp_s2]
grid:  # the paper's two questions for embeddings: reward x settings; cells name rows above.
  "Encoded (+recipe=encoded: 3-step returns, beta 15)":
    "lane reward, recipe": "Encoded TD3 (recipe), lane reward"
    "tile penalty, recipe": "Encoded TD3 (recipe), tile penalty"
    "lane reward, paper settings": "Encoded TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Encoded TD3 (paper settings), tile penalty"
generalisation:  # the reruns and the expert row only: the other rows' checkpoints went with their machine
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (recipe, control), rerun on a fresh machine",
         "Encoded TD3 (recipe), lane reward, rerun on a fresh machine",
         "Encoded TD3 (recipe, no speed floor: wheels in [0, 1]), lane reward, rerun on a fresh machine",
         "Encoded TD3 (recipe, PD expert warm-up), lane reward"]
gifs: true
conclusions: conclusions.md
