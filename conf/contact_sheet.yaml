# python scripts/contact_sheet.py [map=loop_obstacles] [rows=4] [cols=6] [out=docs/randomization_contact_sheet.png]
# Row 0..rows-2: the training ranges (env.kwargs.randomize, with 6 distractors); the last row:
# the held-out set (env.held_out_randomize); a column per seed; frame (0, 0) unrandomised.
defaults:
  - env: lane_following
  - _self_

map: loop_obstacles
rows: 4
cols: 6
distractors: 6
start_pose: [0.9945, 1.2, 1.5707963]   # on the loop, facing its objects
out: docs/randomization_contact_sheet.png

hydra:
  run:
    dir: outputs/contact_sheet/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
