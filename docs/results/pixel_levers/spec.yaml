# The report spec of docs/results/pixel_levers/README.md: which runs make each row and how they are evaluated.
#   duckdrive results spec=docs/results/pixel_levers/spec.yaml runs_root=RUNS
# Prose lives in the .md files it names beside it; tables and figures are generated.
title: "The DrQ raw-CNN recipe: levers after the main report"
notes: notes.md
protocol:  # the protocol of docs/results/learning/spec.yaml
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)": [pixels_drq_b15_s0, pixels_drq_b15_s1, pixels_drq_b15_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15, directed progress)": [pixels_drq_b15dir_s0, pixels_drq_b15dir_s1, pixels_drq_b15dir_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 3, directed progress)": [pixels_drq_b3dir_s0]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, frame stack 3)": [pixels_drq_fs3_s0, pixels_drq_fs3_s1, pixels_drq_fs3_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, LayerNorm + tanh on the CNN features)": [pixels_drq_ln_s0, pixels_drq_ln_s1,
                                                                                             pixels_drq_ln_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0)": [pixels_drq_pre_s0, pixels_drq_pre_s1, pixels_drq_pre_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 1-step returns)": [pixels_drq_n1_s0, pixels_drq_n1_s1, pixels_drq_n1_s2]
  "Raw CNN TD3 (recipe, 3-step returns, no DrQ shifts)": [pixels_drq_noshift_s0, pixels_drq_noshift_s1,
                                                           pixels_drq_noshift_s2]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 15, directed progress)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, beta 3, directed progress)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, frame stack 3)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, LayerNorm + tanh on the CNN features)",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns, pre-tanh penalty 1.0)",
         "Raw CNN TD3 (recipe, DrQ shifts, 1-step returns)",
         "Raw CNN TD3 (recipe, 3-step returns, no DrQ shifts)"]
gifs: true
conclusions: conclusions.md
