"""duckdrive: a headless pybullet lane world, Gymnasium envs, DDPG/TD3 and the training around them.

The library's front door, for use beside Stable-Baselines3, CleanRL and the like:

    import driving
    policy = driving.load_policy("outputs/train/DATE/TIME")    # best.pt, else latest.pt
    env = driving.make_env_from_run("outputs/train/DATE/TIME")  # the env that run trained on
    obs, _ = env.reset(seed=0)
    action = policy.act(obs)

Both resolve on first use (a module `__getattr__`), so `import driving.world` stays
numpy-only: no torch, pybullet or Hydra behind a package import.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from driving.training.factory import load_policy, make_env_from_run

_LAZY = {
    "load_policy": "driving.training.factory",
    "make_env_from_run": "driving.training.factory",
}
__all__ = ["load_policy", "make_env_from_run"]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        # AttributeError (not ImportError) lets `from driving import world` fall back
        # to importing the submodule.
        raise AttributeError(f"module 'driving' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value  # resolve once
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
