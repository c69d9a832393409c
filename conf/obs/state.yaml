# The lane world's privileged state (driving/envs/lane_following.py STATE_FIELDS: lane
# distance, heading error, curvature 0.1/0.25/0.5 m ahead, v, omega, previous action);
# networks: MLP 400-300. A control, not the product's input: it proves the learner.
kind: state
