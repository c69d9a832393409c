"""Metrics to the run folder (one JSON line per record) and to Weights & Biases.

`train.jsonl` and `eval.jsonl` in the run folder hold every record, each with
its `step`; they are the source of truth that compare_runs and reports read.
wandb mirrors them under `train/...` and `eval/...`. Its mode comes from the
environment (`WANDB_MODE`), and is `logger.mode` (offline by default) where the
environment does not set one; tests set `disabled`.
"""

from __future__ import annotations

import json
import logging
import math
import os
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

KINDS = ("train", "eval")


def _clean(value: Any) -> Any:
    # JSON has no NaN or infinity.
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def read_jsonl(path: str | os.PathLike) -> list[dict[str, Any]]:
    path = Path(path)
    if not path.exists():
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


class Logger:
    def __init__(self, run_dir: str | os.PathLike, cfg: Any, config: dict[str, Any] | None = None,
                 resume_step: int | None = None):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        if resume_step is not None:
            self._drop_after(resume_step)
        self._files = {kind: open(self.run_dir / f"{kind}.jsonl", "a") for kind in KINDS}
        self._wandb_run = None
        if cfg.get("wandb", True):
            self._wandb_run = self._init_wandb(cfg, config, resume=resume_step is not None)

    def _drop_after(self, step: int) -> None:
        """A resumed run repeats the steps after its checkpoint: forget their records."""
        for kind in KINDS:
            path = self.run_dir / f"{kind}.jsonl"
            rows = read_jsonl(path)
            kept = [row for row in rows if row.get("step", 0) <= step]
            if len(kept) != len(rows):
                with open(path, "w") as f:
                    f.writelines(json.dumps(row) + "\n" for row in kept)

    def _init_wandb(self, cfg: Any, config: dict[str, Any] | None, resume: bool):
        os.environ.setdefault("WANDB_MODE", cfg.get("mode", "offline"))
        import wandb

        id_file = self.run_dir / "wandb_id.txt"
        run_id = id_file.read_text().strip() if resume and id_file.exists() else None
        run = wandb.init(
            project=cfg.get("project", "duckdrive"), entity=cfg.get("entity"),
            group=cfg.get("group"), tags=list(cfg.get("tags") or []),
            name=cfg.get("name") or self.run_dir.name, dir=str(self.run_dir), config=config,
            id=run_id, resume="allow" if run_id else None,
        )
        if run.id:
            id_file.write_text(run.id)
        log.info("wandb: mode %s, run %s", os.environ["WANDB_MODE"], run.id)
        return run

    def log(self, kind: str, metrics: dict[str, Any], step: int) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown log kind {kind!r} (one of {KINDS})")
        row = {"step": int(step), **{key: _clean(value) for key, value in metrics.items()}}
        f = self._files[kind]
        f.write(json.dumps(row) + "\n")
        f.flush()
        if self._wandb_run is not None:
            self._wandb_run.log({f"{kind}/{key}": value for key, value in metrics.items()},
                                step=int(step))

    def close(self) -> None:
        for f in self._files.values():
            f.close()
        if self._wandb_run is not None:
            self._wandb_run.finish()
            self._wandb_run = None
