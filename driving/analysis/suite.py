"""The held-out benchmark: runs (seeds) and baselines over one suite of conditions, aggregated
as rliable does (Agarwal et al. 2021, google-research/rliable).

    duckdrive evaluate suite=heldout 'runs=[RUN1,RUN2,RUN3]' out=docs/results/heldout

The suite: the training map (each run's own env), test-split generated maps (never a train
seed, never a train road shape: driving/world/generate.py), the shipped maps the runs did not
train on, the held-out appearance set, actuation perturbations and camera jitter. A condition
is env kwargs over the run's own (run_env replaces a key whole: the actuation conditions keep
the run's look, the camera condition keeps only the camera's randomisation). Each run
evaluates `episodes` seeded episodes per condition, cached in its folder by
results.evaluate_run (report_eval_suite_<condition>.json, keyed by the protocol), so a rerun
reads rather than drives. Baselines (the PD expert, `straight` where experts.py has it,
random) drive the first run's env on the privileged state, cached under out/baselines/.

Aggregates follow rliable's definitions, written here in numpy rather than imported: rliable
needs arch and scipy (neither is a dependency of this project) for what is a trimmed mean and
an index draw. A score is one run's success rate on one condition; the
scores of a row form a (runs x conditions) matrix.
  - IQM: the mean of the middle half of all the matrix's scores, floor(n / 4) cut from each
    end of the sorted scores (scipy.stats.trim_mean(x, 0.25), rliable's aggregate_iqm).
  - Stratified bootstrap: each replicate draws, for every condition separately, as many
    runs as there are with replacement (rliable's StratifiedBootstrap without task
    bootstrap): the interval says how the aggregate moves with other seeds on the same
    conditions. 95 % percentile intervals.
  - Performance profile: the fraction of (run, condition) scores above tau (rliable's score
    distribution), with its stratified-bootstrap band.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from driving.analysis.report import md_head, md_row
from driving.analysis.results import evaluate_run, read_json_object
from driving.files import atomic_write, write_text
from driving.training.factory import load_policy, make_env, resolve_checkpoint
from driving.training.rollout import evaluate
from driving.world.generate import MapSpec, parse_generated
from driving.world.map import available_maps

log = logging.getLogger(__name__)
LANE_ENV = "duckdrive/LaneFollowing-v0"
LANEDIR_KEY = "driven_lanedir_consec_m"
"""AIDO's lane-direction metres driven consecutively (metrics.py); where the summaries hold it,
the table shows its share of the lane metres: circles and U-turns lower it."""


@dataclass(frozen=True)
class Condition:
    """One column of the suite: env kwargs over each run's own."""

    name: str
    """File-safe: it names the cache (report_eval_suite_<name>.json)."""
    kind: str
    """train_map | test_map | shipped_map | appearance | actuation | camera | appearance_knob
    (a diagnostic: not in the overall score nor the profile)."""
    env_kwargs: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SuiteSpec:
    """What the suite holds and how it is scored (conf/evaluate.yaml, suites.<name>)."""

    episodes: int = 10
    """Seeded episodes per condition and run."""
    seed: int = 1_000_000
    """Seed of the episodes' starts, the same for every run and baseline."""
    max_episode_steps: int = 1000
    """Steps an episode (1000: 33 s, a lap of the largest generated map from any start)."""
    train_map: bool = True
    """Evaluate each run on its own env (training map and look)."""
    test_maps: int = 20
    """How many test-split generated maps, distinct seeds drawn from test_maps_seed."""
    test_maps_seed: int = 0
    """Seed of the rng that draws the test maps' seeds (the suite's maps are fixed by it)."""
    shipped_maps: bool = True
    """The shipped maps (driving/world/maps) none of the runs trained on."""
    appearance: dict | None = None
    """The held-out appearance set (an env.randomize node); None: no such condition."""
    actuation: dict = field(default_factory=dict)
    """condition name -> env.actuation node (delay, trim, gain)."""
    camera: dict | None = None
    """An env.randomize node that jitters only the camera; None: no such condition."""
    appearance_knobs: bool = False
    """Diagnostic rows: each non-camera knob of `appearance` alone, the training ranges for the
    rest (which knob breaks an agent); kept out of the overall score and the profile."""
    score: str = "success"
    """The summary key that scores a run on a condition (a rate in [0, 1])."""
    reps: int = 50_000
    """Bootstrap replicates of each interval (rliable's default)."""
    profile_reps: int = 2_000
    """... of the performance profile's band (rliable's default for profiles)."""
    bootstrap_seed: int = 0
    """Seed of the bootstrap draws: a regenerated report prints the same intervals."""
    baselines: list = field(default_factory=lambda: ["expert", "straight", "random"])
    """Scripted rows: expert (the PD lane follower), straight (both wheels at one speed), random."""
    baseline_speed: float = 0.5
    """Speed of the expert and of straight (one speed: the two differ by the steering alone;
    0.5 as the results reports' and `duckdrive evaluate policy=expert`'s expert)."""

    @classmethod
    def from_config(cls, node: dict) -> SuiteSpec:
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(node) - names)
        if unknown:
            raise ValueError(f"suite: unknown field(s) {unknown}; known: {sorted(names)}")
        return cls(**node)

    @property
    def protocol(self) -> dict[str, int]:
        return {"episodes": int(self.episodes), "seed": int(self.seed),
                "max_episode_steps": int(self.max_episode_steps)}


# -- the conditions -----------------------------------------------------------------------------

def trained_maps(env_cfg: dict) -> set[str]:
    """The map names a run's env drew from (a generator spec names none); a ValueError where
    it drew test-split maps: the suite would not be held out from it."""
    value = (env_cfg.get("kwargs") or {}).get("map", "large_loop")
    if isinstance(value, dict):
        if value.get("split") == "test":
            raise ValueError(f"env.kwargs.map {value}: trained on the test split, which the suite holds out")
        return set()
    names = {str(v) for v in (value if isinstance(value, list) else [value])}
    for name in names:
        parsed = parse_generated(name)
        if parsed is not None and parsed[0].split == "test":
            raise ValueError(f"env.kwargs.map: trained on test-split map {name}, which the suite holds out")
    return {Path(n).stem if n.endswith((".yaml", ".yml")) else n for n in names}


def held_out_maps(count: int, seed: int) -> list[str]:
    """`count` distinct test-split maps ("test:SEED"), their seeds drawn from `seed`."""
    spec, rng = MapSpec(split="test"), np.random.default_rng(seed)
    seeds: list[int] = []
    while len(seeds) < count:
        s = spec.seed(rng)
        if s not in seeds:
            seeds.append(s)
    return [spec.name(s) for s in seeds]


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-+." else "_" for c in text)


def conditions(spec: SuiteSpec, trained: set[str]) -> list[Condition]:
    """The suite's columns, in table order; `trained`: every map any of the runs trained on."""
    out = [Condition("train_map", "train_map")] if spec.train_map else []
    out += [Condition(_slug(f"map_{m}"), "test_map", {"map": m})
            for m in held_out_maps(spec.test_maps, spec.test_maps_seed)]
    if spec.shipped_maps:
        out += [Condition(f"map_{m}", "shipped_map", {"map": m}) for m in available_maps()
                if m not in trained]
    if spec.appearance:
        out.append(Condition("appearance_held_out", "appearance", {"randomize": dict(spec.appearance)}))
    out += [Condition(_slug(f"actuation_{name}"), "actuation", {"actuation": dict(node)})
            for name, node in spec.actuation.items()]
    if spec.camera:
        out.append(Condition("camera_jitter", "camera", {"randomize": dict(spec.camera)}))
    if spec.appearance and spec.appearance_knobs:
        out += knob_conditions(dict(spec.appearance))
    return out


DIAGNOSTIC_KINDS = frozenset({"appearance_knob"})


def scored(suite: list[Condition]) -> list[int]:
    """The columns the overall score and the profile count (every kind but the diagnostics)."""
    return [k for k, c in enumerate(suite) if c.kind not in DIAGNOSTIC_KINDS]


def knob_conditions(appearance: dict) -> list[Condition]:
    """One condition per knob of the held-out set that differs from the training range
    (RandomizeParams' default), camera knobs excepted (camera_jitter has them)."""
    from driving.envs.randomization import RandomizeParams

    train = RandomizeParams(enabled=True)
    out = []
    for knob, value in appearance.items():
        if knob == "enabled" or knob.startswith("camera_") or not hasattr(train, knob):
            continue
        default = getattr(train, knob)
        same = (value is None and default is None) or (
            value is not None and default is not None
            and np.allclose(np.atleast_1d(value), np.atleast_1d(default)))
        if not same:
            out.append(Condition(_slug(f"knob_{knob}"), "appearance_knob",
                                 {"randomize": {"enabled": True, knob: value}}))
    return out


# -- aggregates (rliable's definitions) --------------------------------------------------------

def iqm(scores: np.ndarray) -> np.ndarray:
    """Interquartile mean over the last axis: floor(n / 4) scores cut from each end of the
    sorted ones, the rest averaged (scipy.stats.trim_mean(x, 0.25, axis=-1))."""
    x = np.sort(np.asarray(scores, dtype=np.float64), axis=-1)
    cut = x.shape[-1] // 4
    return x[..., cut:x.shape[-1] - cut].mean(axis=-1)


def stratified_resamples(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    """(reps, runs, conditions): each replicate redraws the runs of every condition separately,
    with replacement."""
    n_runs, n_conditions = scores.shape
    runs = rng.integers(0, n_runs, size=(reps, n_runs, n_conditions))
    return scores[runs, np.arange(n_conditions)]


def iqm_interval(scores: np.ndarray, reps: int, rng: np.random.Generator,
                 confidence: float = 0.95, chunk: int = 5_000) -> tuple[float, float, float]:
    """(IQM of every score of the runs x conditions matrix, 95 % percentile interval of the
    stratified bootstrap). One run: the interval is the point (no seed to resample)."""
    scores = np.asarray(scores, dtype=np.float64)
    point = float(iqm(scores.reshape(-1)))
    if scores.shape[0] < 2:
        return point, point, point
    replicates = np.concatenate([
        iqm(stratified_resamples(scores, min(chunk, reps - k), rng).reshape(min(chunk, reps - k), -1))
        for k in range(0, reps, chunk)])
    tail = 100 * (1 - confidence) / 2
    lo, hi = np.percentile(replicates, [tail, 100 - tail])
    return point, float(lo), float(hi)


def performance_profile(scores: np.ndarray, taus: np.ndarray, reps: int, rng: np.random.Generator,
                        confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of (run, condition) scores above each tau, and its band (lower, upper)."""
    scores = np.asarray(scores, dtype=np.float64)
    profile = (scores.reshape(-1, 1) > taus).mean(axis=0)
    if scores.shape[0] < 2:
        return profile, profile, profile
    resampled = stratified_resamples(scores, reps, rng).reshape(reps, -1)
    bands = (resampled[:, :, None] > taus).mean(axis=1)
    tail = 100 * (1 - confidence) / 2
    lo, hi = np.percentile(bands, [tail, 100 - tail], axis=0)
    return profile, lo, hi


# -- evaluation --------------------------------------------------------------------------------

BASELINES = {"expert": "PD expert", "straight": "straight", "random": "random"}
"""The scripted rows the suite can drive (SuiteSpec.baselines names them) -> their row names."""


def _baseline_policy(name: str, env: Any, speed: float, seed: int) -> Any:
    from driving import experts

    controllers = {"expert": lambda: experts.LaneFollowingController(speed=speed),
                   "straight": lambda: experts.DriveStraight(speed),
                   "random": lambda: experts.RandomActions(seed)}
    if name not in controllers:
        raise ValueError(f"suite: unknown baseline {name!r} (known: {', '.join(controllers)})")
    return experts.ExpertPolicy(env, controllers[name]())


def evaluate_baseline(name: str, env_cfg: dict, reward_cfg: Any, condition: Condition,
                      protocol: dict, cache_dir: Path, speed: float) -> dict[str, Any]:
    """A scripted policy on env_cfg with the condition's kwargs, on the privileged state;
    cached in cache_dir/suite_<condition>.json, keyed by the protocol, env and reward."""
    env_cfg = {**env_cfg, "max_episode_steps": protocol["max_episode_steps"],
               "kwargs": {**(env_cfg.get("kwargs") or {}), **condition.env_kwargs}}
    if condition.kind != "train_map" and "map" in condition.env_kwargs:
        env_cfg["kwargs"]["start_pose"] = None  # a start pose belongs to the training map
    key = json.loads(json.dumps({"protocol": protocol, "env": env_cfg, "reward": reward_cfg,
                                 "speed": speed}, default=str))
    cache = cache_dir / f"suite_{condition.name}.json"
    if cache.exists():
        try:
            saved = read_json_object(cache)
        except ValueError as err:
            log.warning("%s; evaluating %s again", err, name)
            saved = {}
        if saved.get("key") == key:
            return saved
    env = make_env(env_cfg, reward_cfg, {"kind": "state"})
    try:
        policy = _baseline_policy(name, env, speed, protocol["seed"])
        summary, records = evaluate(env, policy, protocol["episodes"], protocol["seed"],
                                    progress=f"{name} ({condition.name})")
    finally:
        env.close()
    result = {"key": key, "summary": summary, "episodes": records}
    write_text(cache, json.dumps(result, indent=1, default=float))
    return result


def _run_config(run: Path) -> dict:
    config = load_policy(resolve_checkpoint(run)).config
    if (config.get("env") or {}).get("id") != LANE_ENV:
        raise ValueError(f"{run}: the held-out suite is for {LANE_ENV}, not {config['env'].get('id')}")
    return config


def evaluate_suite(groups: dict[str, list[Path]], spec: SuiteSpec, out: Path) -> dict[str, Any]:
    """Every group's runs and every baseline over the suite: {conditions, rows: {name:
    {runs, summaries: [[summary per condition] per run]}}}."""
    unknown = sorted(set(spec.baselines) - set(BASELINES))
    if unknown:
        raise ValueError(f"suite: unknown baseline(s) {unknown} (known: {', '.join(BASELINES)})")
    configs = {run: _run_config(run) for runs in groups.values() for run in runs}
    trained = set().union(*(trained_maps(c["env"]) for c in configs.values()))
    suite = conditions(spec, trained)
    rows: dict[str, dict] = {}
    for name, runs in groups.items():
        rows[name] = {"runs": [str(r) for r in runs], "baseline": False, "summaries": [
            [evaluate_run(run, spec.protocol, env_kwargs=c.env_kwargs or None, tag=f"suite_{c.name}",
                          require=(spec.score,))["summary"] for c in suite] for run in runs]}
    first = configs[next(iter(configs))]
    for baseline in spec.baselines:
        cache_dir = out / "baselines" / baseline
        rows[BASELINES[baseline]] = {"runs": [], "baseline": True, "summaries": [[
            evaluate_baseline(baseline, first["env"], first.get("reward"), c, spec.protocol,
                              cache_dir, spec.baseline_speed)["summary"] for c in suite]]}
    return {"conditions": suite, "rows": rows}


# -- the report --------------------------------------------------------------------------------

def score_matrix(row: dict, key: str) -> np.ndarray:
    """(runs, conditions) of summary[key]; NaN where a summary lacks it."""
    return np.array([[s.get(key, math.nan) for s in run] for run in row["summaries"]], dtype=np.float64)


def _cell(scores: np.ndarray, spec: SuiteSpec, rng: np.random.Generator) -> str:
    if np.isnan(scores).any():
        return "-"
    point, lo, hi = iqm_interval(scores, spec.reps, rng)
    return f"{point:.2f}" if scores.shape[0] < 2 else f"{point:.2f} [{lo:.2f}, {hi:.2f}]"


def _lanedir_share(row: dict, columns: list[int]) -> str:
    """Lane-direction metres over lane metres, summed over the runs and conditions ('-' where a
    summary predates the AIDO metrics)."""
    lanedir = score_matrix(row, LANEDIR_KEY)[:, columns]
    lane = score_matrix(row, "lane_distance_m")[:, columns]
    if np.isnan(lanedir).any() or np.isnan(lane).any() or lane.sum() <= 0:
        return "-"
    return f"{lanedir.sum() / lane.sum():.0%}"


def table(result: dict, spec: SuiteSpec) -> str:
    """One line per condition, then per kind of condition and overall; one column per row
    (IQM [95 % interval]), plus each seeded row's lane-direction share where it is known."""
    suite: list[Condition] = result["conditions"]
    rows = result["rows"]
    seeded = [n for n, r in rows.items() if not r["baseline"]]
    shares = [n for n in seeded if LANEDIR_KEY in rows[n]["summaries"][0][0]]
    head = ["condition", "kind", *(f"{n} (n={len(rows[n]['runs'])})" for n in seeded),
            *(n for n, r in rows.items() if r["baseline"]), *(f"{n}: lane-direction share" for n in shares)]
    lines = md_head(head)
    rng = np.random.default_rng(spec.bootstrap_seed)
    kinds = list(dict.fromkeys(c.kind for c in suite))
    groups = [(c.name, c.kind, [k]) for k, c in enumerate(suite)]
    for kind in kinds:
        columns = [k for k, c in enumerate(suite) if c.kind == kind]
        if len(columns) > 1:
            groups.append((f"**all {kind.replace('_', ' ')}s ({len(columns)})**", kind, columns))
    counted = scored(suite)
    groups.append((f"**overall ({len(counted)} conditions)**", "all", counted))
    for label, kind, columns in groups:
        cells = [_cell(score_matrix(r, spec.score)[:, columns], spec, rng) for r in rows.values()]
        lines.append(md_row([label, kind, *cells, *(_lanedir_share(rows[n], columns) for n in shares)]))
    return "\n".join(lines)


def profile_plot(result: dict, spec: SuiteSpec, out_png: Path) -> Path:
    """Performance profiles of every row: the fraction of its (run, condition) scores above tau."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    taus = np.linspace(0.0, 1.0, 101)
    rng = np.random.default_rng(spec.bootstrap_seed)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    counted = scored(result["conditions"])
    for i, (name, row) in enumerate(result["rows"].items()):
        scores = score_matrix(row, spec.score)[:, counted]
        if np.isnan(scores).any():
            continue
        profile, lo, hi = performance_profile(scores, taus, spec.profile_reps, rng)
        style = "--" if row["baseline"] else "-"
        n = scores.shape[0]
        runs = "" if row["baseline"] else f", {n} run{'s' if n > 1 else ''}"
        ax.step(taus, profile, style, where="post", color=f"C{i}", lw=2, label=f"{name}{runs}")
        if not row["baseline"]:
            ax.fill_between(taus, lo, hi, step="post", color=f"C{i}", alpha=0.2, lw=0)
    ax.set_xlabel(f"{spec.score} rate on a condition (tau)")
    ax.set_ylabel("fraction of (run, condition) scores > tau")
    ax.set_xlim(-0.01, 1.01)  # the drop at tau = 1 (every score 1.0) stays in view
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.set_title(f"performance profile over {len(counted)} held-out conditions "
                 "(band: 95 % stratified bootstrap)", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False, fontsize=8)
    fig.tight_layout()
    atomic_write(out_png, lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return out_png


def _kwargs_text(kwargs: dict) -> str:
    return json.dumps(kwargs, separators=(", ", ": ")) if kwargs else "(the run's own env)"


def write_suite_report(groups: dict[str, list[Path]], spec: SuiteSpec, out: Path, command: str) -> dict:
    """Evaluate (or read the caches), then write out/README.md, profile.png and suite.json;
    returns {row: overall IQM}. Prose in out/notes.md (how the runs were made) goes above the table."""
    out.mkdir(parents=True, exist_ok=True)
    result = evaluate_suite(groups, spec, out)
    suite: list[Condition] = result["conditions"]
    profile_plot(result, spec, out / "profile.png")
    scores = {name: score_matrix(row, spec.score) for name, row in result["rows"].items()}
    counted = scored(suite)
    overall = {name: float(iqm(s[:, counted].reshape(-1))) for name, s in scores.items()}
    data = {"command": command, "protocol": spec.protocol, "score": spec.score,
            "conditions": [{"name": c.name, "kind": c.kind, "env_kwargs": c.env_kwargs} for c in suite],
            "rows": {name: {"runs": row["runs"], "scores": scores[name].tolist(), "iqm": overall[name]}
                     for name, row in result["rows"].items()}}
    write_text(out / "suite.json", json.dumps(data, indent=1, default=float) + "\n")
    p = spec.protocol
    parts = [
        "# The held-out suite", f"    {command}",
        "regenerates this file, profile.png and suite.json (the evaluations are cached: a rerun "
        "of the same protocol reads them). "
        f"Each run (a seed) and each baseline drives {p['episodes']} seeded episodes per condition "
        f"(starts from seed {p['seed']}, at most {p['max_episode_steps']} steps). A cell is the "
        f"interquartile mean of the rows' `{spec.score}` rates with its 95 % stratified-bootstrap "
        f"interval ({spec.reps} replicates: each redraws the runs within every condition), as "
        "rliable defines them (driving/analysis/suite.py). Baselines drive the first run's env "
        "on the privileged state: one run each, no interval. The lane-direction share is AIDO's "
        "driven_lanedir_consec over the lane metres: circles and U-turns lower it.",
        *([notes.read_text().strip()] if (notes := out / "notes.md").exists() else []),
        table(result, spec), "![performance profile](profile.png)",
        "## Conditions\n\nEnv kwargs over each run's own (a key replaces the run's whole node).",
        "\n".join(md_head(["condition", "kind", "env kwargs"])
                  + [md_row([c.name, c.kind, _kwargs_text(c.env_kwargs)]) for c in suite]),
        "## Runs\n\n" + "\n".join(f"- {name}: " + ", ".join(f"`{r}`" for r in row["runs"])
                                 for name, row in result["rows"].items() if not row["baseline"]),
        "Scores per run and condition: suite.json; evaluations: report_eval_suite_<condition>.json "
        "in each run folder, and baselines/ here.",
    ]
    write_text(out / "README.md", "\n\n".join(parts) + "\n")
    log.info("suite: %d conditions, overall IQM %s -> %s", len(suite),
             ", ".join(f"{n} {v:.2f}" for n, v in overall.items()), out / "README.md")
    return overall
