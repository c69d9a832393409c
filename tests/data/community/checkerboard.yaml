# Reproduces a gd1 map with an object kind gym-duckietown knows and we do not
# (`checkerboard`, a calibration pattern): one on the grass, one on the road.
tile_size: 0.585
tiles:
- [grass, grass       , grass     , grass       , grass]
- [grass, curve_left/W, straight/W, curve_left/N, grass]
- [grass, straight/S  , grass     , straight/N  , grass]
- [grass, curve_left/S, straight/E, curve_left/E, grass]
- [grass, grass       , grass     , grass       , grass]
objects:
  board_on_grass:
    kind: checkerboard
    pos: [2.5, 2.5]
    height: 0.1
  board_on_road:
    kind: checkerboard
    pos: [2.5, 1.5]
    height: 0.1
