# The 5 x 5 loop with obstacles: duckies and a parked duckiebot on the
# opposite lane (the right lane stays clear), cones and a barrier beside the road.
tile_size: 0.585
tiles:
- [grass, grass       , grass     , grass       , grass]
- [grass, curve_left/W, straight/W, curve_left/N, grass]
- [grass, straight/S  , grass     , straight/N  , grass]
- [grass, curve_left/S, straight/E, curve_left/E, grass]
- [grass, grass       , grass     , grass       , grass]
objects:
  duckie_north:
    kind: duckie
    pos: [2.5, 1.75]
    rotate: 90
    height: 0.06
  duckie_east:
    kind: duckie
    pos: [3.25, 2.6]
    rotate: 180
    height: 0.06
  bot_south:
    kind: duckiebot
    pos: [2.3, 3.25]
    rotate: 180
    height: 0.12
  cone_1:
    kind: cone
    pos: [2.5, 0.9]
    rotate: 0
    height: 0.08
  cone_2:
    kind: cone
    pos: [0.9, 2.5]
    rotate: 0
    height: 0.08
  cone_3:
    kind: cone
    pos: [4.1, 2.2]
    rotate: 0
    height: 0.08
  barrier_west:
    kind: barrier
    pos: [0.85, 1.5]
    rotate: 90
    height: 0.08
