"""Evaluate a goal-navigation policy over fixed seeded scenarios.

    python scripts/evaluate_nav.py +experiment=nav_td3 +weights=RUN/checkpoints/latest.pt
    python scripts/evaluate_nav.py +experiment=nav_td3 +policy=greedy     (baselines: greedy, random)

Options (all with +): weights (a checkpoint; train.yaml's `checkpoint` node is taken), policy (agent | greedy | random), scenarios (default
nav.final_scenarios), video_episodes (default 3), name (the table's row). The env, reward
and networks come from the checkpoint's own config when it has one. Writes
nav_eval.json, nav_eval.md and videos/ into the Hydra run folder.
"""

import json
import logging
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from driving import checkpoint
from driving.nav_evaluate import (
    agent_policy,
    evaluate_navigation,
    greedy_policy,
    make_eval_env,
    markdown_table,
    random_policy,
    scenario_seeds,
)
from driving.video import VideoRecorder

log = logging.getLogger(__name__)


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    import torch

    torch.set_num_threads(int(cfg.train.num_threads or 1))
    out = Path(HydraConfig.get().runtime.output_dir)
    kind = cfg.get("policy", "agent")
    state = None
    if kind == "agent":
        if not cfg.get("weights"):
            raise ValueError("give +weights=RUN/checkpoints/latest.pt (or +policy=greedy / +policy=random)")
        state = checkpoint.load(cfg.weights)
        if "config" in state:
            cfg = OmegaConf.merge(cfg, OmegaConf.create(
                {k: state["config"][k] for k in ("env", "reward", "algo", "nav") if k in state["config"]}))
    env = make_eval_env(cfg.env, cfg.get("reward"), render_mode="rgb_array")
    if kind == "agent":
        from driving.nav_train import build_agent

        agent = build_agent(cfg, env.observation_space, env.action_space)
        agent.load_state_dict(state["agent"])
        policy = agent_policy(agent)
    elif kind == "greedy":
        policy = greedy_policy(env)
    elif kind == "random":
        policy = random_policy(env, int(cfg.seed))
    else:
        raise ValueError(f"policy: {kind!r} is not agent, greedy or random")
    seeds = scenario_seeds(int(cfg.get("scenarios", cfg.nav.final_scenarios)), int(cfg.nav.scenario_seed))
    video = VideoRecorder(out / "videos", fps=10, max_frames=600)
    result = evaluate_navigation(env, policy, seeds, video, int(cfg.get("video_episodes", 3)),
                                 video_name=kind)
    env.close()
    summary = result.summary()
    name = cfg.get("name", kind)
    (out / "nav_eval.json").write_text(json.dumps(
        {"name": name, "summary": summary, "episodes": result.as_records()}, indent=1))
    table = markdown_table({name: summary})
    (out / "nav_eval.md").write_text(table + "\n")
    print(table)
    return summary["goal_rate"]


if __name__ == "__main__":
    main()
