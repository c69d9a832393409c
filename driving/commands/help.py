"""What each command does and its key options: `duckdrive COMMAND --help` (and
`python scripts/<script>.py --help`) prints this instead of Hydra's config dump.

`--cfg job` prints the whole config, `--info defaults` its defaults list, and `--hydra-help`
Hydra's own flags. Options marked * are required.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

HELP: dict[str, tuple[str, list[tuple[str, str]]]] = {
    "train": ("Train an agent (one loop for every env). With no options: the state recipe, TD3 on "
              "the lane pose of large_loop (laps from 5,000 steps).", [
        ("+recipe=encoded|pixels_drq|pixels", "the recipe on autoencoder embeddings or raw pixels"),
        ("obs.checkpoint=AE/checkpoints/best.pt", "the frozen autoencoder (+recipe=encoded) *"),
        ("+experiment=paper_td3_modified|...", "the paper's settings (paper_ddpg_baseline, ...)"),
        ("map=town", "the map (a shipped name or a YAML path)"),
        ("seed=0  train.total_steps=30000", "seed, budget in env steps"),
        ("train.resume=true hydra.run.dir=RUN", "continue a stopped run"),
        ("--multirun reward.beta=5,10 seed=0,1,2", "a sweep (joblib; hydra/launcher=submitit_slurm|ray)"),
    ]),
    "evaluate": ("Evaluate a run (its best.pt) or a scripted policy on seeded starts: eval.json, "
                 "eval.md and a video.", [
        ("run=RUN", "a run folder or checkpoint file * (unless policy is not agent)"),
        ("policy=agent|expert|greedy|random", "what drives"),
        ("episodes=20  seed=1000000", "episodes, and the seed of their starts"),
        ("map=town", "another map than the run trained on"),
        ("'+env_kwargs.randomize=${env.held_out_randomize}'", "the held-out appearance set"),
        ("suite=heldout 'runs=[RUN1,RUN2]' out=DIR", "the held-out benchmark: test-split maps, "
         "other maps, appearance, actuation, camera; IQM and bootstrap intervals"),
    ]),
    "render": ("Videos of a run or the PD expert: an mp4 per episode (camera | top-down map | "
               "overlay) and a GIF of the first.", [
        ("checkpoint=RUN|controller", "a run folder, a checkpoint, or the PD expert *"),
        ("episodes=3  map=town", "episodes, another map"),
        ("gif=true gif_scale=1.0", "the GIF and its scale"),
    ]),
    "collect": ("Camera frames for autoencoder pretraining: 20,000 frames in resumable shards, "
                "30 % of the segments driven by the PD expert.", [
        ("collect.out_dir=DIR", "where the shards go *"),
        ("collect.total_frames=20000  collect.controller_fraction=0.3", "how many, how driven"),
        ("collect.maps=[large_loop,town]", "maps to mix"),
    ]),
    "pretrain": ("Pretrain the convolutional autoencoder (480-dim embeddings) on collected frames.", [
        ("pretrain.data_dir=DIR", "a folder written by duckdrive collect *"),
        ("pretrain.epochs=3  pretrain.lr=1e-3", "epochs, Adam's learning rate"),
        ("pretrain.lane_head_weight=0.1", "an auxiliary lane-pose head"),
    ]),
    "compare": ("A Markdown table and curves of run or sweep folders.", [
        ("'runs=[multirun/DATE/TIME]'", "run or sweep folders *"),
        ("out=DIR  reference=controller", "where to write; add the PD expert's row"),
    ]),
    "drive": ("The PD expert drives the lane world: an mp4 and the camera's first frame.", [
        ("map=town  steps=600", "the map, how long"),
    ]),
    "results": ("Regenerate a results report from its spec (docs/results/<report>/spec.yaml).", [
        ("spec=docs/results/learning/spec.yaml", "the report's spec *"),
        ("runs_root=RUNS", "the folder holding the runs the spec names *"),
    ]),
    "maps": ("Maps: list the shipped ones, show any as a top-down PNG, generate seeded ones.", [
        ("list | show map=NAME | generate split=train count=10", "the action"),
        ("map=large_loop|train:SEED|test:SEED|PATH", "show: which map"),
    ]),
}


def explained(name: str) -> Callable:
    """Wrap a Hydra command's main so `--help` / `-h` prints HELP[name] and exits 0."""
    def wrap(main: Callable) -> Callable:
        def run(*args, **kwargs):
            if any(a in ("--help", "-h") for a in sys.argv[1:]):
                print(text(name))
                raise SystemExit(0)
            return main(*args, **kwargs)
        run.__doc__, run.__name__, run.__wrapped__ = main.__doc__, main.__name__, main
        return run
    return wrap


def text(name: str) -> str:
    what, options = HELP[name]
    width = max(len(o) for o, _ in options)
    lines = [f"duckdrive {name}: {what}", "", "key options (* required):"]
    lines += [f"  {o:<{width}}  {d}" for o, d in options]
    lines += ["", f"the whole config: duckdrive {name} --cfg job   (defaults: --info defaults; "
              "Hydra's flags: --hydra-help)"]
    return "\n".join(lines)
