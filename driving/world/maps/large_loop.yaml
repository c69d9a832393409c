# An 8 x 7 map like the paper's: a long loop with a right-left chicane in its
# north-west corner, floor around it.
tile_size: 0.585
tiles:
- [floor, floor       , floor        , floor     , floor     , floor     , floor       , floor]
- [floor, floor       , curve_left/W , straight/W, straight/W, straight/W, curve_left/N, floor]
- [floor, curve_left/W, curve_right/S, grass     , grass     , grass     , straight/N  , floor]
- [floor, straight/S  , grass        , grass     , grass     , grass     , straight/N  , floor]
- [floor, straight/S  , grass        , grass     , grass     , grass     , straight/N  , floor]
- [floor, curve_left/S, straight/E   , straight/E, straight/E, straight/E, curve_left/E, floor]
- [floor, floor       , floor        , floor     , floor     , floor     , floor       , floor]
objects:
- kind: house
  pos: [3.5, 3.5]
  rotate: 90
  height: 0.4
- kind: tree
  pos: [5.0, 3.0]
  rotate: 0
  height: 0.25
- kind: sign_stop
  pos: [2.9, 1.1]
  rotate: 0
  height: 0.15
