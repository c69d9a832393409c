"""duckdrive envs, registered by string (importing this module has no other effect)."""

from gymnasium.envs.registration import register, registry

ENVS = {
    "duckdrive/LaneFollowing-v0": ("driving.envs.lane_following:LaneFollowingEnv", 500),
    "duckdrive/GoalNavigation-v0": ("driving.envs.goal_navigation:GoalNavigationEnv", 500),
}


def register_envs() -> None:
    for env_id, (entry_point, steps) in ENVS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps)


register_envs()
