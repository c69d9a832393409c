# @package _global_
# The paper's modified architecture (section 3.3.1): an extra fully connected
# layer on the action in the critic, lower dropout, a 100,000-frame replay.
defaults:
  - ddpg
  - _self_

algo:
  modified_critic: true
  dropout: 0.1

replay:
  capacity: 100000
