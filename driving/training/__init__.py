"""The training layer: the only library code that reads Hydra config.

schema.py (typed config), factory.py (envs, vector envs, agents, policies from
config or a run), replay.py, rollout.py (THE episode loop), metrics.py (per-env
episode metrics, one eval schema), workspace.py (THE training loop).
"""
