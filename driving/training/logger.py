"""Metrics to the run folder (one JSON line per record) and to Weights & Biases.

`train.jsonl` and `eval.jsonl` in the run folder hold every record, each with
its `step`; they are the source of truth that compare_runs and reports read.
wandb mirrors them under `train/...` and `eval/...`. Its mode comes from the
environment (`WANDB_MODE`), and is `logger.mode` (offline by default) where the
environment does not set one; tests set `disabled`.

A run folder holds one history, never two mixed:

- A resumed run (`resume_step` set: the step of the checkpoint it loaded) keeps
  the records up to that step and drops the later ones, which it is about to
  repeat; eval records after the checkpoint's last evaluation (`resume_eval_step`)
  go too, since an evaluation at the checkpoint's own step may have been written
  after it. A torn last line (a crash mid-write) is cut with a warning naming the
  file; a bad line before the last, or a record whose `step` is not a number,
  raises `JsonlError` naming file and line.
- A new run (`resume_step=None`, which includes a resume whose checkpoint is
  gone) in a folder that already holds a history moves it aside, into
  `previous/<YYYYmmdd-HHMMSS>/`, with a warning, and starts empty. What moves
  is `HISTORY` (the records, results.json, the wandb run and its id, tensorboard
  events, `checkpoints/`, `videos/`, an encoded run's `autoencoder.pt`, Hydra's
  train.log and any other log file this process writes in the folder, the results
  report's cached evaluations `report_eval_*.json`) and the
  old run's own Hydra config: Hydra overwrites `.hydra/` before the run starts,
  so each run keeps a copy of it (`CONFIG_COPY`), which moves aside as
  `previous/<time>/.hydra/`. An old checkpoint left in place would become the
  new run's fallback (latest.prev.pt), eval records name their videos by
  relative path and the old checkpoints need their own encoder. Nothing is
  deleted; moving it back by hand restores the old run.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import time
from pathlib import Path
from typing import Any

from driving.files import NUMBER, read_jsonl, write_failure, write_text
from driving.training.jobenv import set_for_job

__all__ = ["CONFIG_COPY", "HISTORY", "KINDS", "Logger", "keep_config_copy",
           "move_history_aside", "read_jsonl", "restore_config_copy"]

log = logging.getLogger(__name__)

KINDS = ("train", "eval")
CONFIG_COPY = ".hydra_run"
"""The run's own copy of its Hydra output folder (.hydra), taken when it (re)starts."""
# What one run leaves in its folder and a new run must not inherit (see the docstring).
# autoencoder.pt: an encoded run's copy of its encoder (factory.AUTOENCODER_COPY), which its
# checkpoints need; train.log: Hydra's log of the job (named after the script); recon/ and
# probe.json: the autoencoder pretraining's, which logs through this Logger too.
HISTORY = ("train.jsonl", "eval.jsonl", "results.json", "wandb_id.txt", "wandb", "tensorboard",
           "checkpoints", "videos", "autoencoder.pt", "train.log", "recon", "probe.json",
           CONFIG_COPY)
# ... and files by pattern: the results report's evaluations of the run's best.pt
# (driving/analysis/results.py), cached in the run folder.
HISTORY_PATTERNS = ("report_eval_*.json",)


def _clean(value: Any) -> Any:
    # JSON has no NaN or infinity.
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _holds_something(path: Path) -> bool:
    if path.is_dir():
        return any(path.iterdir())
    return path.is_file() and path.stat().st_size > 0


def _log_files_in(run_dir: Path) -> list[logging.FileHandler]:
    """The root logger's file handlers that write straight into `run_dir` (Hydra's job log)."""
    return [h for h in logging.getLogger().handlers if isinstance(h, logging.FileHandler)
            and Path(h.baseFilename).parent == run_dir.resolve()]


def move_history_aside(run_dir: str | os.PathLike, config_subdir: str | None = None,
                       ) -> Path | None:
    """Move what `HISTORY` names (and the files this process logs to in `run_dir`) out of
    `run_dir` into `run_dir/previous/<time>/`, the old run's config copy as
    `<time>/<config_subdir>` (Hydra's output_subdir, `.hydra`).

    Returns that folder, or None where the run folder held no history (missing
    or empty files and folders do not count, and stay where they are). A log
    file that moves is reopened at its old path, so this run logs into a new one.
    """
    run_dir = Path(run_dir)
    handlers = _log_files_in(run_dir)
    names = list(dict.fromkeys([*HISTORY, *(Path(h.baseFilename).name for h in handlers),
                                *(p.name for pattern in HISTORY_PATTERNS
                                  for p in sorted(run_dir.glob(pattern)))]))
    found = [name for name in names if _holds_something(run_dir / name)]
    if not found:
        return None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for attempt in range(1000):
        target = run_dir / "previous" / (stamp if attempt == 0 else f"{stamp}-{attempt}")
        try:
            target.mkdir(parents=True)
            break
        except FileExistsError:
            continue
    else:
        raise FileExistsError(f"{run_dir / 'previous'} holds 1000 folders named {stamp}*")
    for handler in handlers:
        handler.acquire()
    try:
        for name in found:
            os.replace(run_dir / name, target / name)  # a rename: same file system, atomic
        for handler in handlers:
            if handler.stream is not None and Path(handler.baseFilename).name in found:
                handler.stream.close()
                handler.stream = None  # a FileHandler opens its file again on the next record
    finally:
        for handler in handlers:
            handler.release()
    if config_subdir and (target / CONFIG_COPY).is_dir():
        os.replace(target / CONFIG_COPY, target / config_subdir)
    log.warning("run folder %s already held another run's records; moved them to %s so the two "
                "histories do not mix (to continue that run instead, move them back and resume)",
                run_dir, target)
    return target


def keep_config_copy(run_dir: str | os.PathLike, config_subdir: str | None) -> None:
    """Copy `run_dir/config_subdir` (what Hydra just wrote there) to `run_dir/CONFIG_COPY`."""
    run_dir = Path(run_dir)
    if not config_subdir or not (run_dir / config_subdir).is_dir():
        return
    staging = run_dir / f"{CONFIG_COPY}.new"
    shutil.rmtree(staging, ignore_errors=True)
    shutil.copytree(run_dir / config_subdir, staging)
    shutil.rmtree(run_dir / CONFIG_COPY, ignore_errors=True)
    os.replace(staging, run_dir / CONFIG_COPY)


def restore_config_copy(run_dir: str | os.PathLike, config_subdir: str | None) -> bool:
    """Put the run's copy back over `run_dir/config_subdir`, undoing what a process that does
    not continue the run (refused, or with nothing to do) had Hydra write there. True where
    there was a copy."""
    run_dir = Path(run_dir)
    copy = run_dir / CONFIG_COPY
    if not config_subdir or not copy.is_dir():
        return False
    for path in copy.iterdir():
        if path.is_file():
            write_text(run_dir / config_subdir / path.name, path.read_text())
    return True


class Logger:
    def __init__(self, run_dir: str | os.PathLike, cfg: Any, config: dict[str, Any] | None = None,
                 resume_step: int | None = None, resume_eval_step: int | None = None,
                 config_subdir: str | None = None, move_aside: bool = True):
        """`move_aside=False`: a new run whose caller moved the older history aside itself
        (before its first log line, which would otherwise go with it)."""
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        if resume_step is not None:
            self._drop_after({"train": resume_step,
                              "eval": resume_step if resume_eval_step is None else resume_eval_step})
        elif move_aside:
            move_history_aside(self.run_dir, config_subdir)
        self._files = {kind: open(self.run_dir / f"{kind}.jsonl", "a") for kind in KINDS}
        self._wandb_run = None
        if cfg.get("wandb", True):
            self._wandb_run = self._init_wandb(cfg, config, resume=resume_step is not None)
        self._tensorboard = self._init_tensorboard() if cfg.get("tensorboard", False) else None

    def _init_tensorboard(self):
        """The same scalars as event files in tensorboard/ (optional: needs the tensorboard package)."""
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError as err:
            raise ImportError("logger=tensorboard needs the tensorboard package: "
                              "pip install tensorboard") from err
        return SummaryWriter(log_dir=str(self.run_dir / "tensorboard"))

    def _drop_after(self, steps: dict[str, int]) -> None:
        """A resumed run repeats what came after its checkpoint: forget those records (per
        kind, those after `steps[kind]`).

        Also cuts a torn last line (read_jsonl leaves it out), so that appending
        does not glue the next record onto it.
        """
        for kind in KINDS:
            path = self.run_dir / f"{kind}.jsonl"
            if not path.exists():
                continue
            kept = [row for row in read_jsonl(path, fields={"step": NUMBER})
                    if row.get("step", 0) <= steps[kind]]
            text = "".join(json.dumps(row) + "\n" for row in kept)
            if path.read_bytes() != text.encode():
                write_text(path, text)

    def _init_wandb(self, cfg: Any, config: dict[str, Any] | None, resume: bool):
        # The environment variable first (wandb.init's mode alone still makes a DNS lookup),
        # then the same mode passed on: wandb keeps the settings of its first run in a process,
        # so a later job (a Hydra multirun in one process) would otherwise run in the first
        # job's mode, e.g. disabled where this one asks for offline.
        mode = set_for_job("WANDB_MODE", str(cfg.get("mode", "offline")))
        import wandb

        id_file = self.run_dir / "wandb_id.txt"
        run_id = id_file.read_text().strip() if resume and id_file.exists() else None
        run = wandb.init(
            project=cfg.get("project", "duckdrive"), entity=cfg.get("entity"),
            group=cfg.get("group"), tags=list(cfg.get("tags") or []),
            name=cfg.get("name") or self.run_dir.name, dir=str(self.run_dir), config=config,
            id=run_id, resume="allow" if run_id else None, mode=mode,
        )
        if run.id:
            write_text(id_file, run.id)
        # The env step is every panel's x axis, also for metrics logged out of step order.
        run.define_metric("env_step")
        for kind in KINDS:
            run.define_metric(f"{kind}/*", step_metric="env_step")
        log.info("wandb: mode %s, run %s", os.environ["WANDB_MODE"], run.id)
        return run

    def log(self, kind: str, metrics: dict[str, Any], step: int) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown log kind {kind!r} (one of {KINDS})")
        row = {"step": int(step), **{key: _clean(value) for key, value in metrics.items()}}
        f = self._files[kind]
        try:
            f.write(json.dumps(row) + "\n")
            f.flush()
        except OSError as err:
            failure = write_failure(f.name, err)
            if failure is None:
                raise
            raise failure from err
        if self._wandb_run is not None:
            self._wandb_run.log(self._wandb_payload(kind, metrics, step), step=int(step))
        if self._tensorboard is not None:
            for key, value in metrics.items():
                if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
                    self._tensorboard.add_scalar(f"{kind}/{key}", value, int(step))

    def _wandb_payload(self, kind: str, metrics: dict[str, Any], step: int) -> dict[str, Any]:
        """Scalars under `kind/`, and an evaluation's video (a path relative to the run) as
        wandb.Video, so the dashboard shows what the policy does beside its numbers."""
        import wandb

        payload: dict[str, Any] = {"env_step": int(step)}
        for key, value in metrics.items():
            if key == "video" and isinstance(value, str):
                path = self.run_dir / value
                if path.exists():
                    payload[f"{kind}/video"] = wandb.Video(str(path), format="mp4")
                continue
            if isinstance(value, (int, float, bool)):
                payload[f"{kind}/{key}"] = value
        return payload

    def close(self) -> None:
        for f in self._files.values():
            f.close()
        if self._tensorboard is not None:
            self._tensorboard.close()
            self._tensorboard = None
        if self._wandb_run is not None:
            self._wandb_run.finish()
            self._wandb_run = None
