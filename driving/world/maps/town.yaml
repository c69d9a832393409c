# A small town: a ring road with a cross street, three-way junctions on the
# ring and a four-way crossing in the middle.
tile_size: 0.585
tiles:
- [floor, floor       , floor     , floor      , floor     , floor       , floor]
- [floor, curve_left/W, straight/W, 3way_left/W, straight/W, curve_left/N, floor]
- [floor, straight/S  , grass     , straight/N , grass     , straight/N  , floor]
- [floor, 3way_left/S , straight/W, 4way       , straight/W, 3way_left/N , floor]
- [floor, straight/S  , grass     , straight/N , grass     , straight/N  , floor]
- [floor, curve_left/S, straight/E, 3way_left/E, straight/E, curve_left/E, floor]
- [floor, floor       , floor     , floor      , floor     , floor       , floor]
objects:
- kind: house
  pos: [2.5, 2.5]
  rotate: 0
  height: 0.35
- kind: tree
  pos: [4.5, 4.5]
  rotate: 0
  height: 0.25
- kind: sign_4_way_intersect
  pos: [3.95, 3.95]
  rotate: 180
  height: 0.15
- kind: trafficlight
  pos: [2.05, 2.05]
  rotate: 0
  height: 0.25
