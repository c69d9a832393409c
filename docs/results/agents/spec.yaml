# The report spec of docs/results/agents/README.md: the front door's agent, seed by seed.
#   make agents SEEDS="0 1 2 3 4"     # trains and evaluates outputs/agent/seed<s>
#   duckdrive results spec=docs/results/agents/spec.yaml runs_root=outputs/agent
# Prose lives in notes.md; tables and figures are generated.
title: "The default agent (`make agent`): TD3 on the lane pose, 10,000 steps, five seeds"
notes: notes.md
protocol:  # the protocol of docs/results/learning/spec.yaml
  episodes: 20
  seed: 1000000
  max_episode_steps: 1000
rows:
  "State TD3 (default, 10,000 steps)": [seed0/td3, seed1/td3, seed2/td3, seed3/td3, seed4/td3]
generalisation:
  maps: [zigzag, loop, town]
  episodes: 5
  rows: ["State TD3 (default, 10,000 steps)"]
gifs: false
