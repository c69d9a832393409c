"""The learning results report: rows of seeded runs, one evaluation protocol, curves with 95 % intervals.

    python scripts/results_report.py runs_root=RUNS out=docs/results/learning

Each row of a report spec (docs/results/<report>/spec.yaml) names its runs (folders under runs_root, one per
seed). Every run's best.pt is evaluated the same way (eval.episodes seeded
starts from eval.seed, eval.max_episode_steps steps, the eval schema of
driving/training/metrics.py); the expert row is the PD lane follower on the
first run's env. A run's evaluation is cached in its folder
(`report_eval_<map>.json`, keyed by the protocol), so regenerating the report
reads rather than reruns it. Each run's small files (those caches, eval.jsonl,
results.json) are also archived beside the report (`<out>/data/<run>/`): a run
folder that is gone (a new machine) is then read from there, so the report
regenerates from the repository alone, as long as the protocol is unchanged.
The report holds the table (mean and 95 % interval across seeds, Student t),
the learning curves of eval return and lane metres, a GIF of each row's median
seed, and per-map generalisation tables.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from driving.analysis.report import md_head, md_row, wall_minutes
from driving.experts import ExpertPolicy, LaneFollowingController
from driving.files import atomic_write, read_jsonl, write_text
from driving.training.factory import load_policy, make_env, resolve_checkpoint
from driving.training.metrics import LaneMetrics
from driving.training.rollout import evaluate
from driving.training.video import EpisodeVideo

log = logging.getLogger(__name__)
COLUMNS = (("success", "laps without termination", "{:.0%}"), ("lane_distance_m", "lane m", "{:.1f}"),
           ("net_lane_distance_m", "net lane m", "{:.1f}"),
           ("terminated", "terminated", "{:.0%}"), ("mean_abs_lateral_m", "|lateral| m", "{:.3f}"),
           ("mean_abs_omega", "|omega| rad/s", "{:.2f}"), ("episode_return", "return", "{:.0f}"))
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def interval(values: list[float]) -> tuple[float, float]:
    """Mean and the half-width of its 95 % t interval (0 for a single value)."""
    v = np.asarray(values, dtype=np.float64)
    if len(v) < 2:
        return float(v.mean()) if len(v) else math.nan, 0.0
    return float(v.mean()), T95.get(len(v) - 1, 1.96) * float(v.std(ddof=1)) / math.sqrt(len(v))


def trained_steps(run: Path) -> int:
    """Env steps the run trained (its latest checkpoint's step, whatever budget it was given)."""
    from driving import checkpoint

    state, _ = checkpoint.load_latest(run / "checkpoints" / "latest.pt", keys=("step",))
    return int(state["step"])


ARCHIVE = "data"
"""The folder beside the report that keeps each run's evaluations and curves (a run-like
folder without checkpoints)."""
ARCHIVE_FILES = ("eval.jsonl", "results.json")
"""What is archived from a run folder besides its report_eval_*.json caches."""


def is_archived(run: Path) -> bool:
    """A run read from the report's archive: its evaluations and curves, no checkpoints."""
    return not (run / "checkpoints").exists()


def archive_run(run: Path, archive: Path, folder: str | None = None) -> Path:
    """Copy the run's evaluation caches, eval.jsonl and results.json to archive/<folder>/:
    the run's folder as the spec names it under runs_root (seed0/td3 keeps seed1/td3 apart),
    its own name by default."""
    kept = archive / (folder or run.name)
    kept.mkdir(parents=True, exist_ok=True)
    for path in [*sorted(run.glob("report_eval_*.json")), *(run / f for f in ARCHIVE_FILES)]:
        if path.exists():
            write_text(kept / path.name, path.read_text())
    return kept


def evaluate_run(run: Path, protocol: dict, map_name: str | None = None,
                 env_kwargs: dict | None = None, tag: str | None = None,
                 require: tuple[str, ...] = ()) -> dict[str, Any]:
    """The run's best.pt under `protocol` (cached in the run folder as report_eval_<tag>.json).

    map_name: another map; env_kwargs: other env kwargs (an appearance set), which become
    part of the protocol the cache is keyed by. require: metric keys a cached summary must
    hold (a cache written before a metric existed lacks it): one that lacks any is rerun.
    """
    if env_kwargs:
        protocol = {**protocol, "env_kwargs": env_kwargs}
    cache = run / f"report_eval_{tag or map_name or 'own'}.json"
    if is_archived(run):
        return _archived_eval(run, cache, protocol, require)
    path = resolve_checkpoint(run)
    identity = {"file": path.name, "bytes": path.stat().st_size, "mtime_ns": path.stat().st_mtime_ns}
    saved = _read_cache(cache) if cache.exists() else None
    if saved is not None:
        if (saved.get("protocol") == protocol and saved.get("identity", identity) == identity
                and set(require) <= set(saved.get("summary", {}))):
            changed = False
            if "env" not in saved or "reward" not in saved:  # written before they were kept:
                saved.update(_configs(load_policy(path).config))  # the archive needs them
                changed = True
            # A run resumed since without a better evaluation keeps its best.pt (and so this
            # cache) but trained longer: the budget and wall time are the run's now.
            from driving.checkpoint import has_checkpoint

            progress = ({"train_steps": trained_steps(run), "wall_min": wall_minutes(run)}
                        if has_checkpoint(run / "checkpoints" / "latest.pt") else {})
            if any(not _same_number(saved.get(k), v) for k, v in progress.items()):
                saved.update(progress)
                changed = True
            if changed:
                write_text(cache, json.dumps(saved, indent=1, default=float))
            return saved
    policy = load_policy(path)
    env = policy.make_env(None, protocol["max_episode_steps"], **(env_kwargs or {}),
                          **({"map": map_name} if map_name else {}))
    try:
        summary, records = evaluate(env, policy, protocol["episodes"], protocol["seed"],
                                    progress=f"{run.name} ({map_name or tag or 'own'})")
    finally:
        env.close()
    result = {"protocol": protocol, "identity": identity, "checkpoint": policy.checkpoint.name,
              "step": policy.step, **_configs(policy.config), "train_steps": trained_steps(run),
              "wall_min": wall_minutes(run), "summary": summary, "episodes": records}
    write_text(cache, json.dumps(result, indent=1, default=float))
    return result


def read_json_object(path: Path) -> dict[str, Any]:
    """A JSON file holding an object with a "summary"; ValueError naming the file otherwise."""
    try:
        data = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not readable JSON ({err}); a torn or foreign file") from err
    if not isinstance(data, dict) or not isinstance(data.get("summary"), dict):
        raise ValueError(f"{path}: not an evaluation record (a JSON object with a 'summary')")
    return data


def _read_cache(cache: Path) -> dict[str, Any] | None:
    """A run's own cached evaluation, or None (to evaluate again) where it is unreadable."""
    try:
        return read_json_object(cache)
    except ValueError as err:
        log.warning("%s; evaluating the run again", err)
        return None


def _same_number(a: Any, b: Any) -> bool:
    """a == b, NaN equal to NaN (a run without a log has a NaN wall time)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _configs(config: dict) -> dict[str, Any]:
    """A checkpoint's env and reward configs as plain JSON (what the caches keep)."""
    return {key: json.loads(json.dumps(config.get(key), default=str)) for key in ("env", "reward")}


def _archived_eval(run: Path, cache: Path, protocol: dict, require: tuple[str, ...]) -> dict[str, Any]:
    """An archived run's cached evaluation, which must be of this very protocol (there is no
    checkpoint to evaluate it again)."""
    if not cache.exists():
        raise FileNotFoundError(f"{cache}: run {run.name} is only archived (no checkpoints) and "
                                "has no evaluation of this kind: pass runs_root holding its folder")
    saved = read_json_object(cache)
    if saved.get("protocol") != protocol:
        raise ValueError(f"{cache}: run {run.name} is only archived, evaluated under protocol "
                         f"{saved.get('protocol')}, not {protocol}: pass runs_root holding its folder "
                         "to evaluate it again")
    missing = sorted(set(require) - set(saved.get("summary", {})))
    if missing:
        log.warning("%s: archived evaluation lacks %s (no checkpoint to rerun it)", cache, missing)
    return saved


def evaluate_expert(env_cfg: dict, protocol: dict, map_name: str | None = None,
                    reward_cfg: dict | None = None) -> dict[str, Any]:
    """The PD lane follower on env_cfg under reward_cfg (None: the env's default reward)."""
    env_cfg = {**env_cfg, "max_episode_steps": protocol["max_episode_steps"],
               "kwargs": {**env_cfg.get("kwargs", {}), **({"map": map_name} if map_name else {})}}
    env = make_env(env_cfg, reward_cfg, {"kind": "state"})
    try:
        summary, records = evaluate(env, ExpertPolicy(env, LaneFollowingController(speed=0.5)),
                                    protocol["episodes"], protocol["seed"])
    finally:
        env.close()
    return {"summary": summary, "episodes": records}


def first_clean_lap(run: Path) -> dict[str, Any] | None:
    """The run's first training-time evaluation in which every episode lapped cleanly (success
    1): {step, wall_min, loadavg}; wall_min from the record (runs since it was logged) or from
    the run's log, None where neither has it (an archive without the log). None: none lapped."""
    records = read_jsonl(run / "eval.jsonl") if (run / "eval.jsonl").exists() else []
    first = next((e for e in records if e.get("success") == 1.0), None)
    if first is None:
        return None
    step = int(first["step"])
    wall = first.get("first_clean_lap_wall_min", first.get("train_wall_min"))
    if wall is None:
        wall = _log_minutes_at(run, f"eval at step {step}:")
    return {"step": step, "wall_min": wall, "loadavg": first.get("loadavg")}


def _log_minutes_at(run: Path, marker: str) -> float | None:
    """Training minutes from the run's log start to the first line holding `marker`, the pauses
    between a stop and its resume left out (the log's segments, as report.wall_minutes)."""
    from datetime import datetime

    total = 0.0
    for log_file in sorted(run.glob("*.log")):
        start = last = None
        for line in log_file.read_text(errors="replace").splitlines():
            try:
                stamp = datetime.strptime(line[1:24], "%Y-%m-%d %H:%M:%S,%f")
            except ValueError:
                continue
            if start is None or ("- replay: " in line and " slots of " in line):
                if start is not None and last is not None:
                    total += (last - start).total_seconds()
                start = stamp
            last = stamp
            if marker in line:
                return (total + (stamp - start).total_seconds()) / 60
    return None


def _median_range(values: list[float], fmt: str) -> str:
    """Median across seeds and the range: `12.0 (8.0-15.0)`; one value alone; '-' for none."""
    v = [float(x) for x in values if x is not None]
    if not v:
        return "-"
    if len(v) == 1 or min(v) == max(v):
        return fmt.format(v[0])
    return f"{fmt.format(float(np.median(v)))} ({fmt.format(min(v))}-{fmt.format(max(v))})"


def _first_lap_cells(results: list[dict]) -> tuple[str, str]:
    """First clean-lap evaluation: steps and wall minutes, median (range) over the seeds that
    lapped, with how many did where not all."""
    laps = [r.get("first_clean_lap") for r in results]
    got = [x for x in laps if x]
    if not got:
        return "never", "-"
    share = "" if len(got) == len(laps) else f" [{len(got)} of {len(laps)}]"
    return (_median_range([x["step"] for x in got], "{:.0f}") + share,
            _median_range([x["wall_min"] for x in got if x.get("wall_min") is not None], "{:.1f}"))


def _cell(values: list[float], fmt: str) -> str:
    mean, half = interval(values)
    if math.isnan(mean):
        return "-"
    return fmt.format(mean) + (f" ± {fmt.format(half).rstrip('%')}" if len(values) > 1 else "")


def _per_seed(summaries: list[dict]) -> str:
    """Each seed's lap rate in brackets (with three seeds, they say more than an interval)."""
    if len(summaries) < 2:
        return ""
    return " (" + "/".join(f"{s['success']:.0%}" for s in summaries) + ")"


def _present(runs_root: Path, name: str, folders: list[str], marker: str = "checkpoints",
             archive: Path | None = None) -> list[Path]:
    """The row's run folders that hold `marker` under runs_root, else their archived copies
    (archive/<folder>, which hold the evaluation caches rather than checkpoints), with a
    warning naming the missing ones' count."""
    kept_marker = {"checkpoints": "report_eval_own.json"}.get(marker, marker)
    runs = []
    for folder in folders:
        if (runs_root / folder / marker).exists():
            runs.append(runs_root / folder)
        elif archive is not None and (archive / folder / kept_marker).exists():
            runs.append(archive / folder)
    if len(runs) < len(folders):
        log.warning("row %s: %d of %d runs found under %s%s", name, len(runs), len(folders), runs_root,
                    f" or {archive}" if archive else "")
    return runs


def _budget(results: list[dict]) -> str:
    """The env steps the runs trained, each distinct value once."""
    return "/".join(sorted({str(r.get("train_steps", "-")) for r in results}))


TURNED_BACK_M = 0.05
"""Lane metres beyond the net lane metres at which an episode counts as turned back (an
episode driven the start's way has them equal: the same lane path either way)."""


def turned_back(result: dict) -> float:
    """The share of a run's episodes driven partly against their start's direction of travel
    (a U-turn, or circles): lane metres more than TURNED_BACK_M above the net lane metres.
    nan where the episodes predate the net lane metres."""
    episodes = result.get("episodes") or []
    if not episodes or any("net_lane_distance_m" not in e for e in episodes):
        return math.nan
    return float(np.mean([e["lane_distance_m"] - e["net_lane_distance_m"] > TURNED_BACK_M
                          for e in episodes]))


def table(rows: dict[str, list[dict]]) -> str:
    """Rows of evaluation summaries (one per seed) -> Markdown, mean ± 95 % interval."""
    names = [c[1] for c in COLUMNS]
    at = names.index("net lane m") + 1
    timed = any("first_clean_lap" in r for rs in rows.values() for r in rs)
    head = ["row", "seeds", "budget (steps)", "best.pt at", "wall min",
            *(["first clean lap at (steps)", "first clean lap (min)"] if timed else []),
            *names[:at], "turned back", *names[at:]]
    lines = md_head(head)
    for name, results in rows.items():
        budget = _budget(results)
        best_at = "/".join(str(r.get("step", "-")) for r in results)
        wall = _cell([r["wall_min"] for r in results if "wall_min" in r], "{:.0f}") if any(
            "wall_min" in r for r in results) else "-"
        # a metric newer than a cached evaluation is "-" (refresh_missing_metrics reruns it)
        cells = [_cell([r["summary"].get(key, math.nan) for r in results], fmt)
                 for key, _, fmt in COLUMNS]
        cells[0] += _per_seed([r["summary"] for r in results])
        cells.insert(at, _cell([turned_back(r) for r in results], "{:.0%}"))
        first = list(_first_lap_cells(results)) if timed else []
        lines.append(md_row([name, len(results), budget, best_at, wall, *first, *cells]))
    return "\n".join(lines)


ABLATION_COLUMNS = (("success", "laps", "{:.0%}"), ("clean_lane_distance_m", "clean lane m", "{:.1f}"),
                    ("mean_abs_lateral_m", "|lateral| m", "{:.3f}"),
                    ("mean_abs_omega", "|omega| rad/s", "{:.2f}"), ("terminated", "terminated", "{:.0%}"))


def grid_table(grid: dict[str, dict[str, str | None]], results: dict[str, list[dict]],
               planned: dict[str, list[str]] | None = None) -> str:
    """The comparison at a glance: one line per input, one column per (reward, settings).

    grid: {input: {column: row name of the spec's rows, or null}}. Each cell reads
    that row's evaluations: laps (each seed's) and net lane metres (lane metres, "m", where an
    evaluation predates them); a row with no runs says
    "not run" (with how many seeds it plans, from `planned`); a cell left out or null is "-".
    """
    columns = list(dict.fromkeys(c for cells in grid.values() for c in cells))
    lines = md_head(["input", *columns])
    for name, cells in grid.items():
        out = []
        for column in columns:
            row = cells.get(column)
            runs = results.get(row) if row else None
            if not row:
                out.append("-")
            elif not runs:
                out.append(f"not run ({len((planned or {}).get(row, []))} seeds planned)")
            else:
                laps = _cell([r["summary"]["success"] for r in runs], "{:.0%}")
                # net lane metres where every seed's evaluation has them (circles cancel)
                net = all("net_lane_distance_m" in r["summary"] for r in runs)
                key, unit = ("net_lane_distance_m", "net m") if net else ("lane_distance_m", "m")
                metres = _cell([r["summary"][key] for r in runs], "{:.1f}")
                out.append(f"laps {laps}{_per_seed([r['summary'] for r in runs])}, {metres} {unit}; "
                           f"{len(runs)} seed{'s' if len(runs) > 1 else ''}, {_budget(runs)} steps")
        lines.append(md_row([name, *out]))
    return "\n".join(lines)


def first_step(evals: list[dict], key: str, threshold: float) -> int | None:
    """The first training-time evaluation step at which `key` reached `threshold`."""
    return next((int(e["step"]) for e in evals if e.get(key, -math.inf) >= threshold), None)


def ablation_table(runs_root: Path, cells: dict[str, list[str]], threshold: float = 0.9,
                   archive: Path | None = None) -> str:
    """Lever ablations at an equal budget: each run's final evaluation (results.json: the
    weights at the end of the budget, not best.pt) and its training-time curve (eval.jsonl):
    the first evaluation step with a lap rate >= threshold and the mean lap rate over the curve."""
    head = (["cell", "seeds"] + [c[1] for c in ABLATION_COLUMNS]
            + [f"first step with >= {threshold:.0%} laps", "mean lap rate over the curve"])
    lines = md_head(head)
    for name, folders in cells.items():
        runs = _present(runs_root, name, folders, "results.json", archive)
        if not runs:
            continue
        finals = [read_json_object(r / "results.json")["summary"] for r in runs]
        curves_ = [read_jsonl(r / "eval.jsonl") for r in runs]
        cells_ = [_cell([f[key] for f in finals], fmt) for key, _, fmt in ABLATION_COLUMNS]
        cells_[0] += _per_seed(finals)
        firsts = [first_step(c, "success", threshold) for c in curves_]
        cells_.append("/".join("never" if s is None else str(s) for s in firsts))
        cells_.append(_cell([float(np.mean([e["success"] for e in c])) for c in curves_], "{:.0%}"))
        lines.append(md_row([name, len(runs), *cells_]))
    return "\n".join(lines)


CURVE_KEYS = (("net_lane_distance_m", "net lane metres per episode"),
              ("lane_distance_m", "lane metres per episode"), ("episode_return", "eval return"))
"""What the learning curves draw, the first key every run of the row has (older runs predate
the net lane metres)."""
PANEL_SERIES = 6
"""At most this many rows in one panel of the curves (small multiples, not 25 lines on one axis)."""


def curve_panels(rows: list[str], grid: dict | None) -> list[tuple[str, list[str]]]:
    """(title, row names) per panel: one per input of the grid (the paper's questions: that
    input's rewards and settings), then the other rows in groups of PANEL_SERIES."""
    panels, placed = [], set()
    for title, cells in (grid or {}).items():
        names = [n for n in dict.fromkeys(cells.values()) if n in rows]
        if names:
            panels.append((title, names[:PANEL_SERIES]))
            placed.update(names[:PANEL_SERIES])
    rest = [n for n in rows if n not in placed]
    for k in range(0, len(rest), PANEL_SERIES):
        part = rest[k:k + PANEL_SERIES]
        panels.append(("other rows" if len(rest) <= PANEL_SERIES else
                       f"other rows ({k // PANEL_SERIES + 1})", part))
    return panels


def curves(rows: dict[str, list[Path]], out_png: Path, grid: dict | None = None) -> None:
    """Learning curves as small multiples: a panel per question (curve_panels), each row's mean
    across seeds with its 95 % band, the legend under each panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    evals = {name: [e for e in (read_jsonl(r / "eval.jsonl") for r in runs) if e]
             for name, runs in rows.items()}
    evals = {name: e for name, e in evals.items() if e}
    panels = curve_panels(list(evals), grid)
    if not panels:
        return
    ncols = 2 if len(panels) > 1 else 1
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.5 * ncols, 5.2 * nrows), squeeze=False)
    for ax, (title, names) in zip(list(axes.flat)[:len(panels)], panels, strict=True):
        labels = set()
        for i, name in enumerate(names):
            runs = evals[name]
            key, label = next(((k, lab) for k, lab in CURVE_KEYS
                               if all(k in x for e in runs for x in e)), CURVE_KEYS[-1])
            labels.add(label)
            steps = sorted(set.intersection(*({int(x["step"]) for x in e} for e in runs)))
            series = [[next(x[key] for x in e if int(x["step"]) == st) for e in runs]
                      for st in steps]
            mean_half = [interval(v) for v in series]
            mean = np.array([m for m, _ in mean_half])
            half = np.array([h for _, h in mean_half])
            ax.plot(steps, mean, label=f"{name} (n={len(runs)})", color=f"C{i}", marker=".")
            ax.fill_between(steps, mean - half, mean + half, alpha=0.15, color=f"C{i}")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(" / ".join(sorted(labels)))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    fig.suptitle("training-time evaluations: mean across seeds and 95 % interval", fontsize=10)
    fig.tight_layout()
    atomic_write(out_png, lambda f: fig.savefig(f, format="png", dpi=90))
    plt.close(fig)


GIF_SOURCES = "gifs.json"  # beside a report's GIFs: which run and checkpoint each was drawn from


def gif_slugs(names: list[str], width: int = 60) -> dict[str, str]:
    """File names (without .gif) for the rows' GIFs, each from its row's name alone: names
    that agree in their first `width` characters all get a hash of the whole name, so adding,
    removing or reordering rows never hands one row's GIF to another."""
    base = {n: "".join(c if c.isalnum() else "_" for c in n.lower()).strip("_")[:width] for n in names}
    counts = Counter(base.values())
    return {n: s if counts[s] == 1 else f"{s[:width - 9]}_{hashlib.sha1(n.encode()).hexdigest()[:8]}"
            for n, s in base.items()}


def _gif_sources(out_gif: Path) -> dict:
    path = out_gif.parent / GIF_SOURCES
    if not path.exists():
        return {}
    try:
        sources = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as err:
        sources = err
    if not isinstance(sources, dict):
        log.warning("%s is not a JSON object (%s): its GIFs are drawn again", path, sources)
        return {}
    return sources


def _record_gif_source(out_gif: Path, run: Path, source: Path) -> None:
    sources = _gif_sources(out_gif)
    sources[out_gif.name] = {"run": run.name, "checkpoint": source.name}
    write_text(out_gif.parent / GIF_SOURCES, json.dumps(dict(sorted(sources.items())), indent=1) + "\n")


def median_gif(runs: list[Path], results: list[dict], out_gif: Path, protocol: dict) -> Path | None:
    """A GIF of the first evaluation episode of the row's median seed (by lane metres).
    An archived median seed keeps the GIF already drawn from it (None where there is none).
    gifs.json beside the GIFs says which run and checkpoint each was drawn from; a GIF from
    another run (the row's median seed changed) is drawn again, or, archived, not shown."""
    order = np.argsort([r["summary"]["lane_distance_m"] for r in results])
    run = runs[int(order[len(order) // 2])]
    drawn = _gif_sources(out_gif).get(out_gif.name)  # None: drawn before gifs.json existed
    same_run = drawn is None or drawn.get("run") == run.name
    if is_archived(run):
        if out_gif.exists() and same_run:
            return out_gif
        why = "no checkpoint" if not out_gif.exists() else f"its GIF is {drawn.get('run')}'s"
        log.warning("%s: the median seed %s is only archived (%s): no GIF", out_gif, run.name, why)
        return None
    source = resolve_checkpoint(run)
    if (out_gif.exists() and same_run and (drawn is None or drawn.get("checkpoint") == source.name)
            and out_gif.stat().st_mtime > source.stat().st_mtime):
        if drawn is None:
            _record_gif_source(out_gif, run, source)
        return out_gif  # drawn from this very checkpoint already
    policy = load_policy(source)
    env = policy.make_env("rgb_array", protocol["max_episode_steps"])
    with tempfile.TemporaryDirectory() as tmp:
        video = EpisodeVideo(tmp, fps=30, gif_frames=150, gif_scale=0.35, gif_every=4)
        video.gif_path = out_gif
        try:
            evaluate(env, policy, 1, protocol["seed"], video.begin)
        except BaseException:
            video.close(discard=True)  # no half-episode GIF under the row's name
            raise
        finally:
            video.close()
            env.close()
    _record_gif_source(out_gif, run, source)
    return out_gif


def write_report(runs_root: Path, out: Path, rows_cfg: dict[str, list[str]], protocol: dict,
                 maps: list[str], generalise: list[str], gifs: bool, title: str, notes: str,
                 generalise_episodes: int | None = None, conclusions: str = "",
                 appearance: dict | None = None, ablations: dict | None = None,
                 grid: dict | None = None, refresh_missing_metrics: bool = False) -> Path:
    """Evaluate every row's runs, then write out/README.md, curves.png and GIFs.

    appearance: {rows: {name: [runs]}, conditions: {name: env kwargs}, episodes, notes}:
    those runs evaluated under each condition (e.g. the held-out appearance set).
    ablations: {cells: {name: [runs]}, notes, threshold}: the lever table (ablation_table).
    grid: {input: {column: row name}}: the comparison at a glance (grid_table), above the table.
    refresh_missing_metrics: rerun the cached evaluations that lack a metric the lane
    metrics now report (otherwise their cells for it read "-").
    """
    require = LaneMetrics.KEYS if refresh_missing_metrics else ()
    unknown = sorted({r for cells in (grid or {}).values() for r in cells.values() if r} - set(rows_cfg))
    if unknown:  # before anything is evaluated
        raise ValueError(f"report spec: grid names rows that its rows lack: {unknown}")
    out.mkdir(parents=True, exist_ok=True)
    archive = out / ARCHIVE
    rows: dict[str, list[Path]] = {}
    for name, folders in rows_cfg.items():
        present = _present(runs_root, name, folders, archive=archive)
        if present:
            rows[name] = present
    if not rows:
        raise FileNotFoundError(f"no run of the report config's rows under runs_root={runs_root} "
                                f"or in {archive}")
    results = {name: [{**evaluate_run(r, protocol, require=require),
                       "first_clean_lap": first_clean_lap(r)} for r in runs]
               for name, runs in rows.items()}
    env_cfg, reward_cfg = _expert_env(rows, results)
    results["PD expert (reference)"] = [evaluate_expert(env_cfg, protocol, reward_cfg=reward_cfg)]
    curves(rows, out / "curves.png", grid)
    glance = ["## The comparison at a glance\n\nLaps without termination (mean ± 95 % "
              "interval, each seed in brackets) and net lane metres (in the start's "
              f"direction of travel) per {protocol['max_episode_steps']}-step episode, from the "
              "table below; - : no such row.", grid_table(grid, results, rows_cfg)] if grid else []
    parts = [f"# {title}", notes.strip(), *glance,
             f"Protocol: best.pt of each run, {protocol['episodes']} episodes from the seeded starts of "
             f"seed {protocol['seed']} (the same poses for every row), {protocol['max_episode_steps']} "
             "steps each. Cells: mean ± 95 % interval across seeds (Student t; with three seeds it is "
             "wide, and a rate's interval can pass 0 % or 100 %), each seed's lap rate in brackets.",
             table(results), "![learning curves](curves.png)"]
    if maps and generalise:
        away = {**protocol, "episodes": int(generalise_episodes or protocol["episodes"])}
        parts.append(f"## Generalisation: the same agents, unchanged, on other maps\n\n"
                     f"{away['episodes']} seeded episodes per map, otherwise the protocol above.")
        for map_name in maps:
            gen = {name: [evaluate_run(r, away, map_name, require=require) for r in rows[name]]
                   for name in generalise if name in rows}
            gen["PD expert (reference)"] = [evaluate_expert(env_cfg, away, map_name, reward_cfg)]
            parts += [f"### {map_name}", table(gen)]
    if appearance and appearance.get("rows"):
        parts += _appearance_section(runs_root, appearance, protocol, require, archive)
    if ablations and ablations.get("cells"):
        parts += ["## Lever ablations", str(ablations.get("notes") or "").strip(),
                  ablation_table(runs_root, ablations["cells"], float(ablations.get("threshold", 0.9)),
                                 archive)]
    if gifs:
        parts.append("## The median seed of each row")
        slugs = gif_slugs(list(rows))
        for name, runs in rows.items():
            gif = median_gif(runs, results[name], out / f"{slugs[name]}.gif", protocol)
            if gif is not None:
                parts.append(f"**{name}**\n\n![{name}]({gif.name})")
    parts.append(conclusions.strip())
    # every run folder the report read (rows, maps, appearance, ablations), archived after it
    used = {f for groups in (rows_cfg, (appearance or {}).get("rows") or {},
                             (ablations or {}).get("cells") or {}) for folders in groups.values()
            for f in folders}
    for folder in sorted(used):
        run = runs_root / folder
        if (run.is_dir() and run.resolve() != (archive / folder).resolve()
                and ((run / "checkpoints").exists() or (run / "results.json").exists())):
            archive_run(run, archive, folder)
    return write_text(out / "README.md", "\n\n".join(p for p in parts if p) + "\n")


def _expert_env(rows: dict[str, list[Path]], results: dict[str, list[dict]]) -> tuple[dict, dict | None]:
    """The env and reward config of the first row's first run (the PD expert row is driven on
    that env under that reward, so its return compares with the first row's): from its
    checkpoint, or from its archived evaluation (reward None in one written before the reward
    was kept: the env's default reward)."""
    name, runs = next(iter(rows.items()))
    if not is_archived(runs[0]):
        configs = _configs(load_policy(resolve_checkpoint(runs[0])).config)
        return configs["env"], configs["reward"]
    env = results[name][0].get("env")
    if env is None:
        raise ValueError(f"{runs[0]}: an archived evaluation without the env config (written "
                         "before it was kept): the PD expert row needs the run folder")
    return env, results[name][0].get("reward")


def _appearance_section(runs_root: Path, appearance: dict, protocol: dict,
                        require: tuple[str, ...] = (), archive: Path | None = None) -> list[str]:
    """One table per appearance condition: the rows' best.pt under those env kwargs."""
    away = {**protocol, "episodes": int(appearance.get("episodes") or protocol["episodes"]),
            "max_episode_steps": int(appearance.get("max_episode_steps") or protocol["max_episode_steps"])}
    parts = ["## Appearance: trained with and without domain randomisation",
             str(appearance.get("notes") or "").strip()]
    for condition, env_kwargs in appearance["conditions"].items():
        rows = {}
        for name, folders in appearance["rows"].items():
            runs = _present(runs_root, name, folders, archive=archive)
            if runs:
                rows[name] = [evaluate_run(r, away, env_kwargs=env_kwargs,
                                           tag=f"appearance_{condition}", require=require)
                              for r in runs]
        if rows:
            parts += [f"### {condition}", table(rows)]
    return parts
