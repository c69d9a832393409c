# A misspelt top-level key: `start_pos` for `start_pose`. Loaded without it, the map would
# silently start anywhere; the loader warns (strict: raises).
tile_size: 0.585
tiles:
- [straight/N]
- [straight/N]
- [straight/N]
start_pos: [[0.29, 0, 0.9], 90]
