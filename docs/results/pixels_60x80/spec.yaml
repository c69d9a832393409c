# The report spec of docs/results/pixels_60x80/README.md: the input-size lever of issue 38.
#   duckdrive train +recipe=pixels_drq obs.height=60 obs.width=80 seed=$s hydra.run.dir=RUNS/seed$s
#   duckdrive results spec=docs/results/pixels_60x80/spec.yaml runs_root=RUNS
# Prose lives in notes.md; tables and figures are generated.
title: "The raw-CNN recipe on 60 x 80 frames: 6.5x the updates, no reliable laps"
notes: notes.md
protocol:  # the protocol of docs/results/learning/spec.yaml
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "Raw CNN TD3 (pixels_drq at 60 x 80)": [seed0, seed1]
gifs: true
