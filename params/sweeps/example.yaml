# A small sweep: python -m fml sweep params/sweeps/example.yaml
name: example
tasks: [CartPole-v1, Pendulum-v1]
agents:
  random: {}
  dfm:
    - {horizon: 20, population: 50}
seeds: [0, 1]
steps: 1500
store: results/example
