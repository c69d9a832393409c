# The report spec of docs/results/learning/README.md: which runs make each row and how they are evaluated.
#   duckdrive results spec=docs/results/learning/spec.yaml runs_root=RUNS
# Prose lives in the .md files it names beside it; tables and figures are generated.
title: "Agents that drive: the recipe, the paper's settings, and the comparison"
notes: notes.md
# Rerun the cached evaluations (report_eval_*.json in the run folders) that predate a metric
# the lane metrics now report; left false, their cells for that metric read "-".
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
  "Encoded TD3 (recipe, no speed floor: wheels in [0, 1])": [encoded_free_speed_s0]
  "Encoded TD3 (recipe, autoencoder with a lane-pose head)": [encoded_lanehead_s0, encoded_lanehead_s1, encoded_lanehead_s2]
  "Encoded TD3 (recipe, 3-step returns)": [encoded_n3_s0, encoded_n3_s1, encoded_n3_s2]
  "Encoded TD3 (recipe, 3-step returns, 30,000 steps, best.pt by centred metres)": [encoded_n3c30k_s0, encoded_n3c30k_s1, encoded_n3c30k_s2]
  "Encoded TD3 (recipe, 3-step returns, LayerNorm + tanh on the embedding)": [encoded_n3ln_s0, encoded_n3ln_s1, encoded_n3ln_s2]
  "Encoded TD3 (recipe, 3-step returns, lane-distance weight beta 6)": [encoded_n3b6_s0, encoded_n3b6_s1, encoded_n3b6_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
  "Encoded TD3 (recipe), tile penalty, terminal -1000 added": [encoded_tile_t1000_s0, encoded_tile_t1000_s1, encoded_tile_t1000_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 10)": [encoded_n3b10_s0, encoded_n3b10_s1, encoded_n3b10_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 6, lane-pose autoencoder)": [encoded_lhn3b6_s0, encoded_lhn3b6_s1, encoded_lhn3b6_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 15)": [encoded_n3b15_s0, encoded_n3b15_s1, encoded_n3b15_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 10, exploration 0.3 -> 0.05)": [encoded_n3b10dec_s0, encoded_n3b10dec_s1, encoded_n3b10dec_s2]
  "Encoded TD3 (recipe, 3-step returns, beta 15), tile penalty": [encoded_r2_tile_s0, encoded_r2_tile_s1, encoded_r2_tile_s2]
  "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), tile penalty": [pixels_drq_tile_s0, pixels_drq_tile_s1, pixels_drq_tile_s2]
  "Encoded TD3 (paper settings), tile penalty": [paper_encoded_tile_s0, paper_encoded_tile_s1, paper_encoded_tile_s2]
  "Raw CNN TD3 (paper settings), lane reward": [paper_pixels_s0, paper_pixels_s1, paper_pixels_s2]
  "Raw CNN TD3 (paper settings), tile penalty": [paper_pixels_tile_s0, paper_pixels_tile_s1, paper_pixels_tile_s2]
  "Encoded TD3 (the recipe now), 2 envs in workers while the learner updates": [encoded_ov2_s0, encoded_ov2_s1, encoded_ov2_s2]
  "Encoded TD3 (the recipe now), one env in series, run beside the 2-env rows": [encoded_seqref_s0]
grid:  # the paper's two questions: input x (reward, settings); cells name rows above.
  # The paper's settings do not use a recipe: one cell per input.
  "Raw CNN (+recipe=pixels_drq)":
    "lane reward, recipe": "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)"
    "tile penalty, recipe": "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), tile penalty"
    "lane reward, paper settings": "Raw CNN TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Raw CNN TD3 (paper settings), tile penalty"
  "Raw CNN (+recipe=pixels, no DrQ)":
    "lane reward, recipe": "Raw CNN TD3 (recipe), lane reward"
    "tile penalty, recipe": "Raw CNN TD3 (recipe), tile penalty"
  "Encoded (+recipe=encoded: 3-step returns, beta 15)":
    "lane reward, recipe": "Encoded TD3 (recipe, 3-step returns, beta 15)"
    "tile penalty, recipe": "Encoded TD3 (recipe, 3-step returns, beta 15), tile penalty"
    "lane reward, paper settings": "Encoded TD3 (paper settings), lane reward"
    "tile penalty, paper settings": "Encoded TD3 (paper settings), tile penalty"
  "Encoded (the earlier recipe: 1-step returns, beta 3)":
    "lane reward, recipe": "Encoded TD3 (recipe), lane reward"
    "tile penalty, recipe": "Encoded TD3 (recipe), tile penalty"
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (recipe, control)", "Encoded TD3 (recipe), lane reward", "Raw CNN TD3 (recipe), lane reward",
         "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns)"]
appearance:
  notes: appearance_notes.md
  episodes: 10
  max_episode_steps: 500
  conditions:
    clean: {randomize: {enabled: false}}
    held-out appearance: {randomize: "${lane_env.held_out_randomize}"}
  rows:
    "Encoded TD3 (recipe), trained clean": [encoded_s0, encoded_s1, encoded_s2]
    "Encoded TD3 (recipe), trained with randomisation": [encoded_rand_s0, encoded_rand_s1, encoded_rand_s2]
    "Raw CNN TD3 (recipe), trained clean": [pixels_s0]
    "Raw CNN TD3 (recipe, DrQ shifts, 3-step returns), trained clean": [pixels_drq_s0, pixels_drq_s1, pixels_drq_s2]
ablations:
  threshold: 0.9
  notes: ablations_notes.md
  cells:
    base: [abl_state_base_s0, abl_state_base_s1, abl_state_base_s2]
    "n-step 3": [abl_state_n3_s0, abl_state_n3_s1, abl_state_n3_s2]
    "expert warm-up": [abl_state_expert_s0, abl_state_expert_s1, abl_state_expert_s2]
    "terminal -1000 replacing (paper)": [abl_state_paperterm_s0, abl_state_paperterm_s1, abl_state_paperterm_s2]
    "no speed floor": [abl_state_nofloor_s0, abl_state_nofloor_s1, abl_state_nofloor_s2]
    "LayerNorm + tanh": [abl_state_ln_s0, abl_state_ln_s1, abl_state_ln_s2]
    "exploration 0.3 -> 0.05": [abl_state_decay_s0, abl_state_decay_s1, abl_state_decay_s2]
    "|omega| penalty 0.1": [abl_state_omega_s0, abl_state_omega_s1, abl_state_omega_s2]
    "frame skip 2": [abl_state_skip2_s0, abl_state_skip2_s1, abl_state_skip2_s2]
    "batch 256, lr 3e-4 (CleanRL)": [abl_state_b256_s0, abl_state_b256_s1, abl_state_b256_s2]
gifs: true
conclusions: conclusions.md
