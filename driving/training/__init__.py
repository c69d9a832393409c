"""The training layer: the only library code that reads Hydra config.

    schema.py     typed config (ConfigStore dataclasses, a docstring per field) and value checks
    factory.py    envs, vector envs, agents from config; load_policy / make_env_from_run from a run
    workspace.py  THE training loop, for every env (num_envs >= 1, overlap, schedules, best.pt)
    collector.py  the training envs behind one face: in-process, or spawned vector-env workers
    replay.py     uint8 replay storing each frame once; one ring per env (VectorReplay)
    rollout.py    THE episode loop (evaluation, videos, reports all use it)
    metrics.py    per-env episode metrics registered by env id, and the one eval schema
    logger.py     train.jsonl / eval.jsonl and wandb; video.py H.264 clips and overlays
    collect.py    frame collection for the autoencoder; export.py the actor as TorchScript
"""
