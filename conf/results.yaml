# duckdrive results spec=docs/results/learning/spec.yaml runs_root=RUNS
# A results report: its spec (which runs make each row, the protocol, the tables) lives beside the
# report in docs/results/<report>/spec.yaml, with the report's hand-written prose in the .md files
# it names; this file holds only how the command runs.
defaults:
  - env@lane_env: lane_following   # a spec's ${lane_env.held_out_randomize}: the held-out appearance set
  - _self_

spec: ???            # docs/results/<report>/spec.yaml
runs_root: ???       # the folder holding the run folders the spec names
# Evaluate again the runs whose cached protocol evaluations lack a metric the report now shows.
refresh_missing_metrics: false
num_threads: 1       # torch threads (one: see driving/commands/__init__.py); null: every core
hydra:
  run:
    dir: outputs/results/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
