# Reproduces gym-duckietown's calibration_map_ext: one straight/E beside a
# calibration tile, start_tile [0, 3] and a start_pose relative to that tile.
tile_size: 0.585
tiles:
- [asphalt   , asphalt         , asphalt, asphalt]
- [asphalt   , asphalt         , asphalt, asphalt]
- [asphalt   , asphalt         , asphalt, asphalt]
- [straight/E, calibration_tile, asphalt, asphalt]
- [asphalt   , asphalt         , asphalt, asphalt]
- [asphalt   , asphalt         , asphalt, asphalt]
- [asphalt   , asphalt         , asphalt, asphalt]
start_tile: [0, 3]
start_pose: [[0.480, 0, 0.2925], 0]
