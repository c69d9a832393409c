"""An actor-only export of a trained run: one ONNX file that a robot or another library runs.

ONNX through torch.export (`torch.onnx.export(dynamo=True)`): TorchScript is deprecated
from torch 2.13, and so is the TorchScript-based ONNX exporter (`dynamo=False`), which
warns that it will be removed. The file needs onnxruntime (and numpy) to run, no torch and
no duckdrive. It holds the encoder and actor in eval mode (no critics, targets or
optimisers; BatchNorm's running statistics, no dropout), in float32 even where the run
acted under bf16 autocast, and everything between the env's observation and its action:

- input `obs`: (batch, *observation shape) as the env gives it, a batch axis in front:
  uint8 (batch, H, W, 3) frames for a pixel policy (the move to channels first and the
  /255 are inside), float32 (batch, D) for a state or encoded one;
- output `action`: float32 (batch, A), already in the env's action bounds.

The export needs the `export` extra (`pip install duckdrive[export]`: onnx, onnxscript,
onnxruntime); running the file needs onnxruntime alone:

    python -c "from driving.training.export import export_actor; export_actor('RUN_DIR', 'actor.onnx')"

    import onnxruntime
    actor = onnxruntime.InferenceSession("actor.onnx")
    action = actor.run(None, {"obs": obs[None]})[0][0]

The run's action bounds, observation kind and step are also in the file's metadata
(`actor.get_modelmeta().custom_metadata_map`).
"""

from __future__ import annotations

import copy
import json
import logging
import warnings
from pathlib import Path
from typing import Any

import torch
from torch import nn

from driving.training.factory import load_policy

OPSET = 18
"""ONNX opset of the file, below torch 2.13's default of 20 so that older runtimes load it
(onnxruntime's compatibility table lists opset 18 from its release 1.14)."""


class ScaledActor(nn.Module):
    """obs (B, ...) as the env gives it -> actions (B, A) in the env's bounds."""

    def __init__(self, encoder: nn.Module, actor: nn.Module, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.encoder, self.actor = encoder, actor
        self.register_buffer("mid", (high + low) / 2)
        self.register_buffer("scale", (high - low) / 2)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(self.encoder(obs)).float() * self.scale + self.mid


def actor_program(agent: Any, pixels: bool) -> Any:
    """The agent's encoder, actor and action scaling as a `torch.onnx.ONNXProgram`.

    Copies of the networks are exported, so the agent's own modules keep their train or
    eval mode. `pixels`: the input is uint8 frames, else float32 vectors."""
    try:
        import onnx  # noqa: F401
        import onnxscript  # noqa: F401
    except ModuleNotFoundError as err:
        raise ModuleNotFoundError(f"the ONNX export needs {err.name}, which the export extra "
                                  "installs: pip install 'duckdrive[export]'") from err
    low = torch.as_tensor(agent.action_low, dtype=torch.float32)
    high = torch.as_tensor(agent.action_high, dtype=torch.float32)
    module = ScaledActor(copy.deepcopy(agent.encoder), copy.deepcopy(agent.actor), low, high)
    module = module.cpu().float().eval()
    # Two observations, not one: torch.export specialises a dimension of size 1.
    example = torch.zeros((2, *agent.obs_shape), dtype=torch.uint8 if pixels else torch.float32)
    batch = torch.export.Dim("batch")
    # The exporter's op registry logs one warning per torchvision op when torchvision is
    # absent; an actor uses none of them.
    registry = logging.getLogger("torch.onnx._internal.exporter._registration")
    level = registry.level
    registry.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            # Raised inside torch.export's pytree code, not by anything this module passes.
            warnings.filterwarnings("ignore", message=r"`isinstance\(treespec, LeafSpec\)`")
            return torch.onnx.export(module, (example,), input_names=["obs"],
                                     output_names=["action"], dynamic_shapes=({0: batch},),
                                     opset_version=OPSET, dynamo=True, verbose=False)
    finally:
        registry.setLevel(level)


def export_agent(agent: Any, out: str | Path, pixels: bool,
                 metadata: dict[str, Any] | None = None) -> Path:
    """Write the agent's actor as one self-contained ONNX file to `out` (atomically).

    `metadata`: more entries for the file's metadata, beside the action bounds and the
    observation kind (values are written as JSON)."""
    from driving.files import atomic_write

    model = actor_program(agent, pixels).model_proto
    entries = {"action_low": [float(v) for v in agent.action_low],
               "action_high": [float(v) for v in agent.action_high],
               "obs_dtype": "uint8" if pixels else "float32",
               "obs_shape": list(agent.obs_shape), **(metadata or {})}
    for key, value in entries.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, json.dumps(value)
    return atomic_write(out, lambda f: f.write(model.SerializeToString()))


def export_actor(checkpoint_or_run_dir: str | Path, out: str | Path) -> Path:
    """Write the run's actor as ONNX to `out` (atomically); return its path."""
    policy = load_policy(checkpoint_or_run_dir)
    algo = policy.config["algo"]
    env = policy.config.get("env", {})
    return export_agent(policy.agent, out, pixels=algo["obs_kind"] == "pixels",
                        metadata={"checkpoint": str(policy.checkpoint), "step": policy.step,
                                  "env_id": env.get("id")})
