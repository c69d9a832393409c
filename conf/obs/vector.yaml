# The env's own vector observation (e.g. Pendulum); networks: MLP 400-300.
kind: vector
