# Reproduces a gd1 map: one column of road, and a start_tile in a second column
# that does not exist. gym-duckietown loads it; we ignore the start_tile.
tile_size: 0.585
tiles:
- [straight/N]
- [straight/N]
- [straight/N]
start_tile: [1, 1]
