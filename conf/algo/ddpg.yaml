# @package _global_
# DDPG as gym-duckietown's baseline runs it (the paper's section 3.2). Every other agent
# field keeps its default (DDPGAgent's constructor, which AlgoConfig reads: Adam 1e-4 / 1e-3,
# tau 0.005, discount 0.99, Gaussian noise 0.1, batch 64, dropout 0.5, separate CNNs).
algo:
  _target_: driving.agents.ddpg.DDPGAgent
  device: ${device}
