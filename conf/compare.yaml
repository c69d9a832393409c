# python scripts/compare_runs.py 'runs=[multirun/2026-12-14/20-00-00]' out=docs/results/sweep
runs: ???        # run or sweep folders; every folder below holding an eval.jsonl is a run
out: outputs/compare
title: Run comparison
notes: ""        # free text placed above the table (budgets, commands)
window: 5        # running-average window of the reward curves (the paper's)
reference: null  # controller: add the scripted PD expert, evaluated like the first run
hydra:
  run:
    dir: outputs/compare/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
