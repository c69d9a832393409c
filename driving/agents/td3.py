"""TD3 (Fujimoto et al., 2018): DDPG with three fixes against overestimation.

- Twin critics; the target takes the smaller of the two target critics.
- Target policy smoothing: clipped Gaussian noise on the target action.
- Delayed policy: the actor and all targets move once every `policy_delay`
  critic updates.
The update itself is `DDPGAgent.update`, which reads these three settings.
"""

from __future__ import annotations

from driving.agents.ddpg import DDPGAgent


class TD3Agent(DDPGAgent):
    num_q = 2

    def __init__(self, *args, policy_noise: float = 0.2, noise_clip: float = 0.5,
                 policy_delay: int = 2, **kwargs):
        super().__init__(*args, policy_noise=policy_noise, noise_clip=noise_clip,
                         policy_delay=policy_delay, **kwargs)
