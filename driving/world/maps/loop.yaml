# The smallest closed loop: four left curves and four straights, driven
# counter-clockwise on the right lane.
tile_size: 0.585
tiles:
- [grass, grass       , grass     , grass       , grass]
- [grass, curve_left/W, straight/W, curve_left/N, grass]
- [grass, straight/S  , grass     , straight/N  , grass]
- [grass, curve_left/S, straight/E, curve_left/E, grass]
- [grass, grass       , grass     , grass       , grass]
objects:
- kind: tree
  pos: [2.5, 2.5]
  rotate: 0
  height: 0.25
