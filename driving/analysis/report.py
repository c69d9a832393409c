"""Compare training runs: a Markdown table and eval-reward curves (the paper's window-5 smoothing)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from driving.files import read_jsonl, write_text

# Keys of the eval schema (driving/training/metrics.py) the table shows where runs have them.
TABLE_KEYS = (
    "success", "lane_distance_m", "tiles_visited", "laps", "mean_abs_lateral_m",
    "mean_abs_heading_rad", "collided", "off_road", "mean_abs_omega",
    "net_displacement_per_step_m", "survival_time_s", "reached_goal", "timed_out", "path_ratio",
)


@dataclass
class Run:
    path: Path
    overrides: list[str]
    evals: list[dict]
    wall_time_s: float | None
    train_steps: int = 0
    extra: dict = field(default_factory=dict)

    common: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The run's config diff from the other runs, without the seed (seeds share a label)."""
        keep = [o for o in self.overrides if o not in self.common
                and not o.startswith(("seed=", "hydra.", "train.num_threads"))]
        return " ".join(keep) or "(common settings)"

    @property
    def seed(self) -> str:
        return next((o.split("=", 1)[1] for o in self.overrides if o.startswith("seed=")), "0")


def wall_minutes(run: Path) -> float:
    """Training wall time from the run's own log: file times break on copies and resumes. The
    log is cut into one segment per training process (each starts by allocating its replay
    buffer, `replay: N slots of ...`), and the segments' spans (first to last timestamped line)
    are added up, so the pause between a stopped run and its `train.resume=true` is not counted
    (nor the minutes the stopped process ran after its last logged line). Minutes; NaN without
    a log."""
    from datetime import datetime

    spans: list[list] = []
    for log_file in run.glob("*.log"):
        first = True
        # a log is text the run wrote, but a stray byte (a torn write, a binary tool's output)
        # must not stop a report: undecodable bytes are replaced
        for line in log_file.read_text(errors="replace").splitlines():
            if not (line.startswith("[") and len(line) > 24):
                continue
            try:
                stamp = datetime.strptime(line[1:24], "%Y-%m-%d %H:%M:%S,%f")
            except ValueError:
                continue
            if first or ("- replay: " in line and " slots of " in line):
                spans.append([stamp, stamp])
                first = False
            spans[-1][1] = stamp
    total = sum((end - start).total_seconds() for start, end in spans)
    return total / 60 if total > 0 else math.nan


def _overrides(path: Path) -> list:
    """A run's .hydra/overrides.yaml: the list of command-line overrides; ValueError naming the
    file where it is not one."""
    try:
        overrides = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not readable YAML ({err})") from err
    if overrides is not None and not isinstance(overrides, list):
        raise ValueError(f"{path}: holds a {type(overrides).__name__}, not Hydra's list of "
                         "overrides (key=value strings)")
    return overrides or []


def find_runs(roots: list[str | os.PathLike]) -> list[Run]:
    """Every folder under `roots` (runs or sweep folders) that holds an eval.jsonl."""
    runs = []
    for root in roots:
        root = Path(root)
        if not root.exists():
            raise FileNotFoundError(f"compare_runs: {root} does not exist")
        for ev in sorted(root.rglob("eval.jsonl")):
            folder = ev.parent
            ov_path = folder / ".hydra" / "overrides.yaml"
            overrides = _overrides(ov_path) if ov_path.exists() else []
            evals = read_jsonl(ev)
            train = read_jsonl(folder / "train.jsonl")
            minutes = wall_minutes(folder)
            wall = None if math.isnan(minutes) else 60 * minutes
            steps = max([int(r.get("step", 0)) for r in train[-1:] + evals[-1:]] or [0])
            runs.append(Run(folder, [str(o) for o in overrides or []], evals, wall, steps))
    if len(runs) > 1:
        common = set(runs[0].overrides).intersection(*(set(r.overrides) for r in runs[1:]))
        for r in runs:
            r.common = tuple(sorted(common))
    return runs


def smooth(values: np.ndarray, window: int = 5) -> np.ndarray:
    """Running average over the last `window` points (the paper's smoothing)."""
    out = np.empty_like(values, dtype=np.float64)
    for k in range(len(values)):
        out[k] = np.mean(values[max(0, k - window + 1):k + 1])
    return out


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def md_row(cells) -> str:
    """One Markdown table row; a `|` inside a cell (|lateral|) is escaped, not a column break."""
    return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"


def md_head(head: list[str]) -> list[str]:
    return [md_row(head), "|" + "---|" * len(head)]


def natural_key(text: str) -> list:
    """Sort key that orders numbers by value: `beta=3` before `beta=10`."""
    import re

    return [(0, float(part), "") if re.fullmatch(r"-?\d+(\.\d+)?", part) else (1, 0.0, part)
            for part in re.split(r"(-?\d+(?:\.\d+)?)", text) if part]


def _mean(values: list) -> float | None:
    nums = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)
            and not math.isnan(float(v))]
    return sum(nums) / len(nums) if nums else None


def markdown_table(runs: list[Run]) -> str:
    """One row per run (its last evaluation), sorted by label then seed with numbers by value,
    and a mean row after each label that has more than one seed. `criterion` is the metric
    by which the run kept its best.pt."""
    present = [k for k in TABLE_KEYS if any(k in (r.evals[-1] if r.evals else {}) for r in runs)]
    head = ["run", "seed", "steps", "wall time (min)", "criterion", "final eval return"] + present
    lines = md_head(head)
    groups: dict[str, list[Run]] = {}
    for r in sorted(runs, key=lambda r: (natural_key(r.label), natural_key(r.seed))):
        groups.setdefault(r.label, []).append(r)
    for label, rs in groups.items():
        for r in rs:
            last = r.evals[-1] if r.evals else {}
            row = [f"`{label}`", r.seed, str(r.train_steps),
                   _fmt(r.wall_time_s / 60 if r.wall_time_s is not None else None),
                   last.get("criterion") or "-",
                   _fmt(last.get("episode_return"))] + [_fmt(last.get(k)) for k in present]
            lines.append(md_row(row))
        if len(rs) > 1:
            lasts = [r.evals[-1] if r.evals else {} for r in rs]
            crit = {e.get("criterion") for e in lasts} - {None}
            row = [f"`{label}`", f"mean of {len(rs)}",
                   _fmt(_mean([r.train_steps for r in rs])),
                   _fmt(_mean([r.wall_time_s / 60 for r in rs if r.wall_time_s is not None])),
                   ", ".join(sorted(crit)) or "-",
                   _fmt(_mean([e.get("episode_return") for e in lasts]))]
            lines.append(md_row(row + [_fmt(_mean([e.get(k) for e in lasts])) for k in present]))
    return "\n".join(lines)


CURVE_KEYS = (("episode_return", "eval return"), ("lane_distance_m", "lane metres per episode"),
              ("mean_abs_lateral_m", "mean |lateral| (m)"), ("mean_abs_omega", "mean |omega| (rad/s)"),
              ("reached_goal", "goal rate"), ("collided", "collision rate"))


def bootstrap_band(curves: np.ndarray, resamples: int = 1000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Percentile-bootstrap 95 % interval of the mean across seeds (rows), per column."""
    rng = np.random.default_rng(seed)
    n = curves.shape[0]
    means = np.stack([np.nanmean(curves[rng.integers(0, n, n)], axis=0) for _ in range(resamples)])
    return np.nanpercentile(means, 2.5, axis=0), np.nanpercentile(means, 97.5, axis=0)


def plot_curves(runs: list[Run], out_png: Path, window: int = 5, title: str = "") -> None:
    """Reward and driving-metric curves: the running mean (the paper's window) of each seed,
    then their mean with a bootstrap 95 % interval across seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[str, list[Run]] = {}
    for r in runs:
        if r.evals and all("step" in e for e in r.evals):
            groups.setdefault(r.label, []).append(r)
    keys = [(k, name) for k, name in CURVE_KEYS
            if any(k in e for rs in groups.values() for r in rs for e in r.evals)]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.8), squeeze=False)
    for ax, (key, name) in zip(axes[0], keys, strict=True):
        for label, rs in sorted(groups.items()):
            steps = sorted({int(e["step"]) for r in rs for e in r.evals})
            curves = []
            for r in rs:
                rows = [e for e in r.evals if key in e and e[key] is not None]
                if not rows:
                    continue
                s = np.array([e["step"] for e in rows], dtype=float)
                v = smooth(np.array([e[key] for e in rows], dtype=float), window)
                curves.append(np.interp(steps, s, v, right=np.nan))
            if not curves:
                continue
            c = np.array(curves)
            line, = ax.plot(steps, np.nanmean(c, axis=0), label=f"{label} (n={len(curves)})")
            if len(curves) > 1:
                lo, hi = bootstrap_band(c)
                ax.fill_between(steps, lo, hi, alpha=0.2, color=line.get_color())
        ax.set_xlabel("environment steps")
        ax.set_ylabel(f"{name} (running mean, window {window})")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title or "evaluations: mean and bootstrap 95 % interval across seeds", fontsize=9)
    fig.tight_layout()
    tmp = out_png.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, out_png)


def controller_reference(run: Run, speed: float = 0.5) -> dict:
    """Evaluate the scripted PD expert exactly as `run` was evaluated: its evaluation env (eval
    env_kwargs and episode length), reward, episodes and seeded starts, from its checkpoint's
    config (read as data only)."""
    from driving.experts import ExpertPolicy, LaneFollowingController
    from driving.training.factory import load_run_config, run_env
    from driving.training.metrics import EVAL_SEED_OFFSET
    from driving.training.rollout import evaluate

    cfg, path = load_run_config(run.path)
    ev = cfg.get("eval") or {}
    pixels = {**cfg, "obs": {"kind": "pixels", "height": (cfg.get("obs") or {}).get("height", 120),
                             "width": (cfg.get("obs") or {}).get("width", 160)}}
    max_steps = ev.get("max_episode_steps")
    env = run_env(pixels, run.path, None, int(max_steps) if max_steps else None,
                  **(ev.get("env_kwargs") or {}))
    seed = ev.get("seed")
    seed = int(seed) if seed is not None else int(cfg.get("seed", 0)) + EVAL_SEED_OFFSET
    try:
        summary, _ = evaluate(env, ExpertPolicy(env, LaneFollowingController(speed=speed)),
                              int(ev.get("episodes", 5)), seed)
    finally:
        env.close()
    return summary


def _eval_setting(run: Run) -> str:
    """What decides a run's evaluation numbers besides its policy: env, eval settings, reward,
    seed (one reference row per distinct value)."""
    import json

    from driving.training.factory import load_run_config

    cfg, _ = load_run_config(run.path)
    keys = ("env", "eval", "reward", "seed")
    return json.dumps({k: cfg.get(k) for k in keys}, sort_keys=True, default=str)


def write_report(roots: list, out_dir: str | os.PathLike, title: str = "Run comparison",
                 window: int = 5, notes: str = "", reference: str | None = None) -> Path:
    runs = find_runs(roots)
    if not runs:
        raise ValueError(f"compare_runs: no eval.jsonl under {', '.join(map(str, roots))}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "eval_reward.png"
    plot_curves(runs, png, window, title)
    if reference == "controller":
        # one reference row per distinct evaluation setting, each evaluated as its runs were
        settings: dict[str, Run] = {}
        for r in runs:
            settings.setdefault(_eval_setting(r), r)
        for i, r in enumerate(settings.values()):
            name = "PD controller (reference)" if len(settings) == 1 else \
                f"PD controller (reference, as {r.path.name})"
            runs.append(Run(r.path, [name], [controller_reference(r)], None, 0,
                            common=r.common, extra={"reference": i}))
    common = " ".join(f"`{o}`" for o in runs[0].common) or "none"
    text = (f"# {title}\n\n{notes}\n\nSettings shared by every run: {common}\n\n"
            f"{markdown_table(runs)}\n\n![eval reward]({png.name})\n")
    return write_text(out / "report.md", text)
