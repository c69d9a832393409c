# Reproduces duckietown-world's gd1 MOOC_modcon (7 x 29 tiles there): a loop whose
# start_tile [2, 2] is a straight/E on the loop's top row, with the same start_pose.
# gym-duckietown reads start_pose relative to the start tile's corner (metres, z
# counting rows downward): x = 2 * 0.585 + 0.48 = 1.65, z = 2 * 0.585 + 0.2925 = 1.4625,
# on the road, heading east. Read as world metres it lands on grass at tile (0, 0).
tile_size: 0.585
tiles:
- [grass, grass       , grass     , grass     , grass     , grass       , grass]
- [grass, grass       , grass     , grass     , grass     , grass       , grass]
- [grass, curve_left/W, straight/E, straight/E, straight/E, curve_left/N, grass]
- [grass, straight/N  , grass     , grass     , grass     , straight/S  , grass]
- [grass, curve_left/S, straight/E, straight/E, straight/E, curve_left/E, grass]
- [grass, grass       , grass     , grass     , grass     , grass       , grass]
- [grass, grass       , grass     , grass     , grass     , grass       , grass]
start_tile: [2, 2]
start_pose: [[0.48, 0, 0.2925], 0]
objects: {}
