# duckdrive maps list | show | generate   (python scripts/maps.py list | show | generate)
#   duckdrive maps list                                  # shipped maps and the generated splits
#   duckdrive maps show map=test:1000003+junctions       # a top-down PNG: shipped name, generated name or YAML path
#   duckdrive maps generate split=test count=20 out=maps/test
defaults:
  - override hydra/job_logging: stdout  # no maps.log among the PNGs and YAMLs
  - _self_

action: list          # list | show | generate (or give it first, without action=)
map: loop             # show: a shipped map, a generated one (train:SEED, test:SEED, +junctions, +no-objects, +6-8x5-9) or a path
px_per_tile: 96       # show: pixels a tile in the PNG
lanes: true           # show: draw the right-lane centres with arrows along the travel direction
split: train          # generate: train | test
count: 10             # generate: how many maps
first_seed: null      # generate: the first seed (null: the split's first); seeds follow one by one
width: null           # generate: tiles across, [lo, hi] (null: the generator's default range)
height: null          # generate: tiles down, [lo, hi]
intersections: false  # generate: 3-way and 4-way junctions
objects: true         # generate: scenery off the road
out: outputs/maps     # show writes OUT/<map>.png; generate writes OUT/<name>.yaml
hydra:
  run:
    dir: ${out}
  output_subdir: null
  job:
    chdir: false
