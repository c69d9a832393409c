# A staircase road north-east: alternating right and left curves, then a
# straight exit. Not a loop: the episode ends where the road does.
tile_size: 0.585
tiles:
- [grass, grass        , grass        , grass        , grass        , straight/N  , grass]
- [grass, grass        , grass        , grass        , grass        , straight/N  , grass]
- [grass, grass        , grass        , grass        , curve_right/N, curve_left/E, grass]
- [grass, grass        , grass        , curve_right/N, curve_left/E , grass       , grass]
- [grass, grass        , curve_right/N, curve_left/E , grass        , grass       , grass]
- [grass, curve_right/N, curve_left/E , grass        , grass        , grass       , grass]
- [grass, straight/N   , grass        , grass        , grass        , grass       , grass]
objects: []
start_tile: [1, 6]
