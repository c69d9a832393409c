"""Agents: small objects with `act(obs, explore)`, `update(batch)`, `state_dict()`.

They never import the env or the logger.
"""

from driving.agents.ddpg import DDPGAgent
from driving.agents.td3 import TD3Agent

__all__ = ["DDPGAgent", "TD3Agent"]
