# @package _global_
# TD3 with the paper's modified architecture (see ddpg_modified.yaml).
defaults:
  - td3
  - _self_

algo:
  modified_critic: true
  dropout: 0.1

replay:
  capacity: 100000
