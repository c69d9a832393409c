"""An actor-only export of a trained run: TorchScript, what a robot or another library loads.

TorchScript rather than ONNX: torch.jit ships with torch (no extra dependency, nothing
to install on the robot beyond torch), keeps the uint8 -> float conversion and the
action scaling inside the file, and loads with `torch.jit.load` alone. The file holds
the encoder and actor in eval mode (no critics, targets or optimisers): a pixel run's
68 MB checkpoint becomes a few MB.

    python -c "from driving.training.export import export_actor; export_actor('RUN_DIR', 'actor.pt')"
    actor = torch.jit.load("actor.pt"); action = actor(torch.from_numpy(obs)[None])[0]
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from driving.training.factory import load_policy


class ScaledActor(nn.Module):
    """obs (B, ...) as the env gives it -> actions (B, A) in the env's bounds."""

    def __init__(self, encoder: nn.Module, actor: nn.Module, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.encoder, self.actor = encoder, actor
        self.register_buffer("mid", (high + low) / 2)
        self.register_buffer("scale", (high - low) / 2)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(self.encoder(obs)).float() * self.scale + self.mid


def export_actor(checkpoint_or_run_dir: str | Path, out: str | Path) -> Path:
    """Write the run's actor as TorchScript to `out` (atomically); return its path."""
    from driving.files import atomic_write

    policy = load_policy(checkpoint_or_run_dir)
    agent = policy.agent
    module = ScaledActor(agent.encoder, agent.actor, torch.as_tensor(agent.action_low),
                         torch.as_tensor(agent.action_high)).eval()
    scripted = torch.jit.script(module)
    return atomic_write(out, lambda f: torch.jit.save(scripted, f))
