# Reproduces a gd1 map of duckietown-world: a floor tag at y = 3.42 m on a map
# 2.925 m (5 tiles) tall, placed in duckietown-world's upward-row frame.
# gym-duckietown loads it; we skip the tag with a warning (strict: an error).
tile_size: 0.585
tiles:
- [grass, grass       , grass     , grass       , grass]
- [grass, curve_left/W, straight/W, curve_left/N, grass]
- [grass, straight/S  , grass     , straight/N  , grass]
- [grass, curve_left/S, straight/E, curve_left/E, grass]
- [grass, grass       , grass     , grass       , grass]
objects:
  tag_off_map:
    kind: floor_tag
    pose: {~SE2Transform: {p: [1.2, 3.42], theta_deg: 0}}
  duckie_on_map:
    kind: duckie
    pos: [2.5, 2.5]
    height: 0.06
