# Written in gym-duckietown's style: no tile_size line would fail, so it has one;
# tiles without orientation, objects as a list with pos/rotate/height/optional.
tile_size: 0.585
tiles:
- [floor    , floor         , floor     , floor]
- [floor    , curve_left/W  , curve_left/N, asphalt]
- [floor    , curve_left/S  , curve_left/E, asphalt]
- [floor    , floor         , floor     , floor]
objects:
- kind: duckie
  pos: [2.1, 2.9]
  rotate: 180
  height: 0.08
  optional: true
- kind: sign_blank
  pos: [2.08, 1.05]
  rotate: 90
  height: 0.18
- kind: cone
  pos: [0.5, 0.5]
  rotate: 0
  scale: 0.5
start_tile: [1, 1]
