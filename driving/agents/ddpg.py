"""DDPG (Lillicrap et al., 2016), as the Duckietown baseline runs it.

One update serves DDPG and TD3 (td3.py): TD3 is this agent with twin critics
(`num_q = 2`), target policy smoothing (`policy_noise`, `noise_clip`) and a
delayed actor (`policy_delay`). Networks work in normalised actions, [-1, 1];
`act` scales to the env's bounds and `update` scales stored actions back.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from contextlib import AbstractContextManager
from typing import Any, Protocol

import numpy as np
import torch
from torch import nn

from driving.agents.device import metrics_out, to_device, use_bf16
from driving.agents.networks import build_networks


class Batch(Protocol):
    """What `update` reads; `driving.training.replay.Batch` is one."""

    obs: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    # optional: `discount` (B,), the per-transition bootstrap discount of an n-step replay


def _float_state(modules: Iterable[nn.Module]) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Parameters and float buffers (BatchNorm statistics) that Polyak averaging moves,
    and integer buffers (BatchNorm's batch counters) that it copies."""
    floats, ints = [], []
    for module in modules:
        floats += list(module.parameters())
        for buf in module.buffers():
            (floats if buf.is_floating_point() else ints).append(buf)
    return floats, ints


def random_shift(images: torch.Tensor, pad: int, generator: torch.Generator | None = None,
                 gather: bool | None = None) -> torch.Tensor:
    """DrQ's augmentation: each image [N, H, W, C] shifted by its own random integer offset
    in [-pad, pad] per axis, edges replicated (the same as padding by `pad` with the border
    pixels and taking a random H x W crop). Works on uint8 (no float copy).

    Two ways to the same pixels from the same draws: on a GPU (gather=None there) one
    advanced-indexing gather, no host sync; on the CPU the batch padded once and each
    image's crop copied (the offsets come to the host), 3-7x faster here than the gather
    (2.6-6.5 against 19 ms for 64 frames of 120 x 160 at load 3; scripts/benchmark.py agent).
    """
    n, h, w = images.shape[:3]
    dev = images.device
    dy = torch.randint(-pad, pad + 1, (n, 1), device=dev, generator=generator)
    dx = torch.randint(-pad, pad + 1, (n, 1), device=dev, generator=generator)
    if gather is None:
        gather = dev.type != "cpu"
    if not gather:
        if pad == 0:
            return images.clone()
        rows = torch.cat([images[:, :1].expand(-1, pad, -1, -1), images,
                          images[:, -1:].expand(-1, pad, -1, -1)], dim=1)
        padded = torch.cat([rows[:, :, :1].expand(-1, -1, pad, -1), rows,
                            rows[:, :, -1:].expand(-1, -1, pad, -1)], dim=2)
        out = torch.empty_like(images)
        for i, (y, x) in enumerate(zip((dy[:, 0] + pad).tolist(), (dx[:, 0] + pad).tolist(),
                                       strict=True)):
            out[i] = padded[i, y:y + h, x:x + w]
        return out
    rows = (torch.arange(h, device=dev) + dy).clamp_(0, h - 1)  # [N, H]
    cols = (torch.arange(w, device=dev) + dx).clamp_(0, w - 1)  # [N, W]
    batch = torch.arange(n, device=dev)[:, None, None]
    return images[batch, rows[:, :, None], cols[:, None, :]]


class DDPGAgent:
    num_q = 1

    def __init__(self, obs_shape: tuple[int, ...], obs_kind: str, action_low: list[float],
                 action_high: list[float], device: str = "cpu", actor_lr: float = 1e-4,
                 critic_lr: float = 1e-3, tau: float = 0.005, discount: float = 0.99,
                 exploration_noise: float = 0.1, policy_noise: float = 0.0,
                 noise_clip: float = 0.5, policy_delay: int = 1, batch_size: int = 64,
                 shared_encoder: bool = False, dropout: float = 0.5,
                 modified_critic: bool = False, action_hidden: int = 64, bf16: bool | str = False,
                 channels_last: bool = False, vector_hidden: list[int] | None = None,
                 layer_norm: bool = False, augment_shift: int = 0, preact_penalty: float = 0.0):
        self.device = torch.device(device)
        self.preact_penalty = float(preact_penalty)
        if augment_shift and obs_kind != "pixels":
            raise ValueError(f"algo.augment_shift={augment_shift}: random shifts are for image "
                             f"observations, this agent reads {obs_kind} ones")
        self.augment_shift = int(augment_shift)
        self._augment_gen = torch.Generator(device=self.device).manual_seed(
            int(torch.initial_seed()) % 2**31)
        self.obs_shape = tuple(obs_shape)
        self.tau, self.discount = tau, discount
        self.exploration_noise = exploration_noise
        self.policy_noise, self.noise_clip, self.policy_delay = policy_noise, noise_clip, policy_delay
        self.batch_size = batch_size
        self.shared_encoder = shared_encoder
        self.bf16 = use_bf16(bf16, self.device, "algo.bf16")
        low = np.asarray(action_low, dtype=np.float32)
        high = np.asarray(action_high, dtype=np.float32)
        if low.shape != high.shape or low.ndim != 1 or not np.all(high > low):
            raise ValueError(f"action bounds must be 1-D with high > low, got {low} and {high}")
        self.action_low, self.action_high = low, high
        self._action_scale = torch.as_tensor((high - low) / 2, device=self.device)
        self._action_mid = torch.as_tensor((high + low) / 2, device=self.device)

        encoder, actor, critic = build_networks(
            obs_kind, obs_shape, len(low), self.num_q, shared_encoder=shared_encoder,
            dropout=dropout, modified_critic=modified_critic, action_hidden=action_hidden,
            channels_last=channels_last, vector_hidden=vector_hidden, layer_norm=layer_norm)
        self.encoder, self.actor, self.critic = (m.to(self.device) for m in (encoder, actor, critic))
        self.encoder_target, self.actor_target, self.critic_target = (
            copy.deepcopy(m).eval().requires_grad_(False)
            for m in (self.encoder, self.actor, self.critic))
        # The critic trains the shared encoder; the actor only reads its features.
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(
            [*self.encoder.parameters(), *self.critic.parameters()], lr=critic_lr, fused=True)
        online = (self.encoder, self.actor, self.critic)
        target = (self.encoder_target, self.actor_target, self.critic_target)
        self._online_floats, self._online_ints = _float_state(online)
        self._target_floats, self._target_ints = _float_state(target)
        self.num_updates = 0
        self._training = True

    # -- acting ---------------------------------------------------------------------------
    def _autocast(self) -> AbstractContextManager:
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.bf16)

    def _train_mode(self, training: bool) -> None:
        if training != self._training:
            for module in (self.encoder, self.actor, self.critic):
                module.train(training)
            self._training = training

    @torch.inference_mode()
    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        """Action in the env's bounds for one observation (or a batch of them)."""
        self._train_mode(False)
        single = obs.ndim == len(self.obs_shape)
        obs_t = torch.as_tensor(obs, device=self.device)
        if single:
            obs_t = obs_t.unsqueeze(0)
        with self._autocast():
            action = self.actor(self.encoder(obs_t)).float()
        if explore and self.exploration_noise > 0:
            action = (action + self.exploration_noise * torch.randn_like(action)).clamp_(-1, 1)
        action = (action * self._action_scale + self._action_mid).cpu().numpy()
        return action[0] if single else action

    # -- learning -------------------------------------------------------------------------
    @torch.no_grad()
    def target_q(self, reward: torch.Tensor, next_obs: torch.Tensor,
                 terminated: torch.Tensor, discount: torch.Tensor | None = None) -> torch.Tensor:
        """r + discount * Q'(s', a'), bootstrapping through truncation (time limits)
        and never through termination. Shapes (B, 1); `discount` per transition (an n-step
        replay's gamma^k) or None for self.discount."""
        with self._autocast():
            next_features = self.encoder_target(next_obs)
            next_action = self.actor_target(next_features)
            if self.policy_noise > 0:
                noise = (torch.randn_like(next_action) * self.policy_noise).clamp(
                    -self.noise_clip, self.noise_clip)
                next_action = (next_action + noise).clamp(-1, 1)
            next_q = self.critic_target(next_features, next_action).min(dim=0).values
        gamma = self.discount if discount is None else discount
        return reward + gamma * (1.0 - terminated) * next_q.float()

    def update(self, batch: Batch) -> dict[str, float | torch.Tensor]:
        """One critic step (and every policy_delay-th an actor and target step); metrics are
        floats on the CPU and 0-d tensors on a GPU (device.metrics_out: no host sync)."""
        self._train_mode(True)
        obs, next_obs = to_device(batch.obs, self.device), to_device(batch.next_obs, self.device)
        if self.augment_shift:  # DrQ: each observation shifted on its own
            obs = random_shift(obs, self.augment_shift, self._augment_gen)
            next_obs = random_shift(next_obs, self.augment_shift, self._augment_gen)
        action = (to_device(batch.action, self.device) - self._action_mid) / self._action_scale
        reward = to_device(batch.reward, self.device, torch.float32).view(-1, 1)
        terminated = to_device(batch.terminated, self.device, torch.float32).view(-1, 1)
        discount = getattr(batch, "discount", None)
        if discount is not None:
            discount = to_device(discount, self.device, torch.float32).view(-1, 1)
        target_q = self.target_q(reward, next_obs, terminated, discount)

        with self._autocast():
            features = self.encoder(obs)
            qs = self.critic(features, action)
        # The sum over Qs of each one's mean squared TD error.
        critic_loss = (qs.float() - target_q).square().mean(dim=(1, 2)).sum()
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        self.num_updates += 1
        metrics = {"critic_loss": critic_loss.detach(), "q": qs[0].detach().float().mean()}

        if self.num_updates % self.policy_delay == 0:
            # Shared: detached features. Separate: raw observations, and the critic's own
            # encoder runs without grad (the actor's gradient does not need it).
            # The critic's weights get no gradient here: only the action's path is needed.
            actor_input = features.detach()
            self.critic.requires_grad_(False)
            with self._autocast():
                preact = self.actor.preact(actor_input)
                pi = torch.tanh(preact)
                actor_loss = -self.critic.q1(actor_input, pi, detach_encoder=True).float().mean()
            if self.preact_penalty:  # keeps the actor off the tanh's flat corners
                actor_loss = actor_loss + self.preact_penalty * preact.float().square().mean()
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.critic.requires_grad_(True)
            self.actor_opt.step()
            self._soft_update()
            metrics["actor_loss"] = actor_loss.detach()
            # Share of action components in the tanh's flat tails (|a| > 0.99, where its
            # gradient is below 0.02): near 1 the actor has stopped learning from the critic.
            metrics["actor_saturated"] = (pi.detach().float().abs() > 0.99).float().mean()
        return metrics_out(metrics, self.device)

    @torch.no_grad()
    def _soft_update(self) -> None:
        torch._foreach_lerp_(self._target_floats, self._online_floats, self.tau)
        for target, online in zip(self._target_ints, self._online_ints, strict=True):
            target.copy_(online)

    # -- state ------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "encoder": self.encoder.state_dict(),
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "encoder_target": self.encoder_target.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "num_updates": self.num_updates,
            # DrQ's shifts: a resumed run draws the ones it would have drawn, not the first again
            "augment_rng": self._augment_gen.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name in ("encoder", "actor", "critic", "encoder_target", "actor_target",
                     "critic_target", "actor_opt", "critic_opt"):
            getattr(self, name).load_state_dict(state[name])
        self.num_updates = int(state["num_updates"])
        if "augment_rng" in state:  # absent from checkpoints written before it was saved
            self._augment_gen.set_state(state["augment_rng"])
