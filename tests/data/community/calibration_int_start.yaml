# Reproduces gym-duckietown's calibration_map_int: asphalt only (no road), a
# start_tile [0, 3] on it, a start_pose relative to that tile and a checkerboard
# (a kind gym-duckietown draws for camera calibration) in front of it.
tile_size: 0.585
tiles:
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
- [asphalt, asphalt, asphalt, asphalt]
start_tile: [0, 3]
start_pose: [[0.480, 0, 0.2925], 0]
objects:
  checkerboard:
    kind: checkerboard
    pos: [1.5, 3.5]
    rotate: 180
    height: 0.17
    static: False
