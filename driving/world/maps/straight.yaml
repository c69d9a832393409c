# A straight two-lane road running north, 8 tiles long, grass either side.
tile_size: 0.585
tiles:
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
- [grass, straight/N, grass]
objects: []
start_tile: [1, 7]
