# The report spec of docs/results/encoded_fast/README.md: the encoded recipe from nothing on
# an autoencoder of 5,000 frames.
#   make encoded FRAMES=5000 SEED=$s ENCODED=RUNS/seed$s      # s = 0, 1, 2
#   duckdrive results spec=docs/results/encoded_fast/spec.yaml runs_root=RUNS
# Prose lives in notes.md; tables and figures are generated.
title: "Embeddings from nothing in minutes: the encoded recipe on an autoencoder of 5,000 frames"
notes: notes.md
protocol:  # the protocol of docs/results/learning/spec.yaml
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "Encoded TD3 (recipe), autoencoder of 5,000 frames": [seed0/td3, seed1/td3, seed2/td3]
generalisation:
  maps: [loop, town]
  episodes: 5
  rows: ["Encoded TD3 (recipe), autoencoder of 5,000 frames"]
gifs: false
