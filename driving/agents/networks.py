"""Actor and critic networks: the paper's CNN (its Table 1), MLP heads, encoders.

Two observation kinds, chosen from the observation space (`obs_kind`):
- "pixels": HxWx3 uint8 frames -> `PaperCNN` -> the heads of gym-duckietown's
  baseline (actor 4032 -> 512 -> a; critic 4032 -> 256, concat a, -> 128 -> 1).
- "vector": flat float vectors (the paper's 480-dim encoded state) -> MLP heads
  of 400 -> 300 for actor and critic.

An encoder maps observations to a flat feature vector and says how long it is
(`out_dim`). A head never assumes a size: the CNN's output size comes from a
dummy forward pass, so any input size that the convolutions accept works.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

PIXEL_ACTOR_HIDDEN = (512,)
PIXEL_CRITIC_STATE_HIDDEN = (256,)
PIXEL_CRITIC_JOINT_HIDDEN = (128,)
VECTOR_HIDDEN = (400, 300)


def obs_kind(shape: Sequence[int], dtype: np.dtype) -> str:
    """'pixels' for an HxWx3 uint8 image, 'vector' for a flat float vector."""
    shape = tuple(shape)
    if len(shape) == 3 and np.dtype(dtype) == np.uint8:
        return "pixels"
    if len(shape) == 1 and np.issubdtype(np.dtype(dtype), np.floating):
        return "vector"
    raise ValueError(
        f"no network for observations of shape {shape} and dtype {np.dtype(dtype)}: "
        "expected an HxWxC uint8 image or a 1-D float vector"
    )


def _activation(name: str) -> nn.Module:
    if name == "relu":
        return nn.ReLU()
    if name == "leaky_relu":
        return nn.LeakyReLU()
    raise ValueError(f"unknown activation {name!r} (relu or leaky_relu)")


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int | None, activation: str) -> nn.Sequential:
    """Linear layers with `activation` after each hidden one; no output activation."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), _activation(activation)]
        in_dim = width
    if out_dim is not None:
        layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


class PaperCNN(nn.Module):
    """The paper's Table 1: four 32-channel convolutions, each with BatchNorm.

    Kernels 8, 4, 4, 4 with strides 2, 2, 2, 1 and no padding; LeakyReLU then
    BatchNorm after each, in gym-duckietown's order. 120 x 160 frames flatten to
    32 x 9 x 14 = 4032 features. Takes uint8 (B, H, W, C) and does the move to
    channels first and the /255 itself, on whatever device it lives on.
    layer_norm: LayerNorm + tanh on the flat features (DrQ-v2's trunk, without its
    linear projection), so the heads read features on one bounded scale.
    """

    def __init__(self, obs_shape: Sequence[int], channels: int = 32, channels_last: bool = False,
                 layer_norm: bool = False):
        super().__init__()
        height, width, in_channels = obs_shape
        self.channels_last = channels_last
        layers: list[nn.Module] = []
        for kernel, stride in ((8, 2), (4, 2), (4, 2), (4, 1)):
            layers += [
                nn.Conv2d(in_channels, channels, kernel, stride=stride),
                nn.LeakyReLU(),
                nn.BatchNorm2d(channels),
            ]
            in_channels = channels
        self.convs = nn.Sequential(*layers, nn.Flatten())
        # Eval mode so that the dummy pass leaves the BatchNorm statistics alone.
        self.convs.eval()
        try:
            with torch.no_grad():
                self.out_dim = int(self.convs(torch.zeros(1, obs_shape[2], height, width)).shape[1])
        except RuntimeError as err:
            raise ValueError(
                f"PaperCNN: a {height}x{width} input is too small for its convolutions "
                "(it needs at least 50x50)"
            ) from err
        self.convs.train()
        self.norm = nn.Sequential(nn.LayerNorm(self.out_dim), nn.Tanh()) if layer_norm else None
        if channels_last:
            self.to(memory_format=torch.channels_last)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        # A permuted NHWC tensor already has the channels_last layout: keep it so,
        # or make it plain NCHW.
        # Under bf16 autocast the first convolution would cast a float copy to bf16: make
        # the bf16 copy directly (the same values: 0-255 are exact in bf16, and x / 255 is
        # rounded once either way), one 4-byte intermediate fewer per pixel.
        dev = obs.device.type
        low = torch.is_autocast_enabled(dev) and torch.get_autocast_dtype(dev) == torch.bfloat16
        x = obs.permute(0, 3, 1, 2).to(torch.bfloat16 if low else torch.float32).div_(255.0)
        if not self.channels_last:
            x = x.contiguous()
        features = self.convs(x)
        return self.norm(features) if self.norm is not None else features


class FlatEncoder(nn.Module):
    """The encoder of vector observations: a float cast (and with layer_norm, LayerNorm + tanh).

    layer_norm: DrQ-v2's trunk normalisation. The autoencoder's embeddings reach
    the MLPs with per-dimension std from 0.013 to 1.9; LayerNorm puts them on one
    scale and tanh bounds them.
    """

    def __init__(self, obs_shape: Sequence[int], layer_norm: bool = False):
        super().__init__()
        self.out_dim = int(np.prod(obs_shape))
        self.norm = nn.Sequential(nn.LayerNorm(self.out_dim), nn.Tanh()) if layer_norm else None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.reshape(obs.shape[0], -1).float()
        return self.norm(x) if self.norm is not None else x


class FeatureInput(nn.Module):
    """Stands where an encoder would when the input is already features."""

    def __init__(self, out_dim: int):
        super().__init__()
        self.out_dim = out_dim

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return features


def make_encoder(kind: str, obs_shape: Sequence[int], channels_last: bool = False,
                 layer_norm: bool = False) -> nn.Module:
    if kind == "pixels":
        return PaperCNN(obs_shape, channels_last=channels_last, layer_norm=layer_norm)
    if kind == "vector":
        return FlatEncoder(obs_shape, layer_norm)
    raise ValueError(f"unknown observation kind {kind!r} (pixels or vector)")


class Actor(nn.Module):
    """encoder -> dropout -> MLP -> tanh, so actions come out in [-1, 1]."""

    def __init__(self, encoder: nn.Module, action_dim: int, hidden: Sequence[int],
                 dropout: float = 0.0, activation: str = "relu"):
        super().__init__()
        self.encoder = encoder
        self.dropout = nn.Dropout(dropout) if dropout > 0 else nn.Identity()
        self.head = mlp(encoder.out_dim, hidden, action_dim, activation)

    def preact(self, obs: torch.Tensor) -> torch.Tensor:
        """The head's output before the tanh (what an action penalty keeps small)."""
        return self.head(self.dropout(self.encoder(obs)))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.preact(obs))


class EnsembleLinear(nn.Module):
    """`num` independent linear layers run as one batched matmul: (num, B, in) -> (num, B, out).

    Initialised as nn.Linear is, member by member. `members` picks a slice of them.
    """

    def __init__(self, num: int, in_features: int, out_features: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(num, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(num, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor, members: slice = slice(None)) -> torch.Tensor:
        if members == slice(None):
            # No slice op: its backward would zero and copy a full-size gradient.
            return torch.baddbmm(self.bias, x, self.weight)
        return torch.baddbmm(self.bias[members], x, self.weight[members])


class EnsembleMLP(nn.Module):
    """`mlp`, for `num` members at once."""

    def __init__(self, num: int, in_dim: int, hidden: Sequence[int], out_dim: int | None,
                 activation: str):
        super().__init__()
        widths = [in_dim, *hidden] + ([out_dim] if out_dim is not None else [])
        self.layers = nn.ModuleList(
            EnsembleLinear(num, a, b) for a, b in zip(widths[:-1], widths[1:], strict=True))
        self.act = _activation(activation)
        self.last_activated = out_dim is None

    def forward(self, x: torch.Tensor, members: slice = slice(None)) -> torch.Tensor:
        for index, layer in enumerate(self.layers):
            x = layer(x, members)
            if self.last_activated or index < len(self.layers) - 1:
                x = self.act(x)
        return x


class Critic(nn.Module):
    """`num_q` Q functions (1 for DDPG, 2 for TD3's twin critics), evaluated together.

    Each Q: its state features and (optionally) an action branch join, then an MLP.
    gym-duckietown's baseline: features -> 256, concatenate the raw action, -> 128 -> 1.
    The paper's modified critic adds a fully connected layer on the action before it
    joins (`action_hidden`). With no state branch this is the TD3 paper's MLP critic:
    concat(s, a) -> 400 -> 300 -> 1. The heads of all Qs are batched matmuls
    (`EnsembleLinear`): one op per layer instead of one per layer and Q.
    `encoders` holds one encoder per Q (each Q its own CNN) or a single one whose
    features all Qs read.
    """

    def __init__(self, encoders: Sequence[nn.Module], num_q: int, action_dim: int,
                 state_hidden: Sequence[int], joint_hidden: Sequence[int],
                 action_hidden: Sequence[int] = (), dropout: float = 0.0,
                 activation: str = "relu"):
        super().__init__()
        if len(encoders) not in (1, num_q):
            raise ValueError(f"critic: {len(encoders)} encoders for {num_q} Q functions")
        self.num_q = num_q
        self.encoders = nn.ModuleList(encoders)
        feature_dim = encoders[0].out_dim
        self.dropout = nn.Dropout(dropout) if dropout > 0 else nn.Identity()
        self.state_net = EnsembleMLP(num_q, feature_dim, state_hidden, None, activation)
        self.action_net = EnsembleMLP(num_q, action_dim, action_hidden, None, activation)
        joint_in = (state_hidden[-1] if state_hidden else feature_dim) + (
            action_hidden[-1] if action_hidden else action_dim)
        self.joint = EnsembleMLP(num_q, joint_in, joint_hidden, 1, activation)

    def _features(self, obs: torch.Tensor, members: slice) -> torch.Tensor:
        if len(self.encoders) == 1:
            features = self.encoders[0](obs)
            n = len(range(self.num_q)[members])
            return features.unsqueeze(0).expand(n, *features.shape)
        return torch.stack([encoder(obs) for encoder in self.encoders[members]])

    def forward(self, obs: torch.Tensor, action: torch.Tensor, detach_encoder: bool = False,
                members: slice = slice(None)) -> torch.Tensor:
        """Q values, shape (number of members, B, 1)."""
        if detach_encoder:
            with torch.no_grad():
                features = self._features(obs, members)
        else:
            features = self._features(obs, members)
        state = self.state_net(self.dropout(features), members)
        action = self.action_net(action.unsqueeze(0).expand(state.shape[0], *action.shape),
                                 members)
        return self.joint(torch.cat([state, action.to(state.dtype)], dim=-1), members)

    def q1(self, obs: torch.Tensor, action: torch.Tensor,
           detach_encoder: bool = False) -> torch.Tensor:
        """The first Q alone (the actor's objective), shape (B, 1)."""
        return self.forward(obs, action, detach_encoder, members=slice(0, 1))[0]


def build_networks(obs_kind: str, obs_shape: Sequence[int], action_dim: int, num_q: int,
                   shared_encoder: bool = False, dropout: float = 0.0,
                   modified_critic: bool = False, action_hidden: int = 64,
                   channels_last: bool = False, vector_hidden: Sequence[int] | None = None,
                   layer_norm: bool = False) -> tuple[nn.Module, Actor, Critic]:
    """(encoder, actor, critic) for an observation kind.

    Separate encoders (the paper's networks): the returned encoder passes
    observations through unchanged and the actor and every Q network own a CNN.
    Shared encoder: the returned encoder is the one CNN; the actor and the Q
    networks read its features (the agent trains it through the critic and hands
    the actor detached features).
    Dropout sits between the CNN and the heads (pixels only: the paper's
    encoded-state MLPs have none).
    """
    if obs_kind == "pixels":
        actor_hidden, state_hidden, joint_hidden = (
            PIXEL_ACTOR_HIDDEN, PIXEL_CRITIC_STATE_HIDDEN, PIXEL_CRITIC_JOINT_HIDDEN)
        activation = "leaky_relu"
    elif obs_kind == "vector":
        widths = tuple(int(w) for w in vector_hidden) if vector_hidden else VECTOR_HIDDEN
        actor_hidden, state_hidden, joint_hidden = widths, (), widths
        activation, dropout = "relu", 0.0
    else:
        raise ValueError(f"unknown observation kind {obs_kind!r} (pixels or vector)")
    action_layers = (action_hidden,) if modified_critic else ()

    shared = make_encoder(obs_kind, obs_shape, channels_last, layer_norm) if shared_encoder else None

    def head_encoder() -> nn.Module:
        if shared is not None:
            return FeatureInput(shared.out_dim)
        return make_encoder(obs_kind, obs_shape, channels_last, layer_norm)

    # Without a shared encoder, observations pass through to each network's own.
    encoder = shared if shared is not None else nn.Identity()
    actor = Actor(head_encoder(), action_dim, actor_hidden, dropout, activation)
    # Features that all Qs share (a shared CNN, or vectors, whose encoder has no
    # weights) need one encoder, not one per Q.
    one_input = shared is not None or (obs_kind == "vector" and not layer_norm)
    encoders = [head_encoder()] if one_input else [head_encoder() for _ in range(num_q)]
    critic = Critic(encoders, num_q, action_dim, state_hidden, joint_hidden, action_layers,
                    dropout, activation)
    return encoder, actor, critic
