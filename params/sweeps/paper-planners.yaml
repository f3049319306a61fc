# The planner comparison (notebook 02_planner_comparison) at paper scale: the learned-model half,
# the faithful DFM agent trained 20,000 steps with each planner at each model-step budget
# (1,000, 4,000 = the faithful agent's, 16,000), on the three tasks of the notebook's paper
# parameters (params/02_planner_comparison/paper.yaml says why not the Swimmer), seeds 0-2.
# Planners that cannot act in a task are skipped (mcts on box actions, mppi on discrete). The notebook's paper parameters read this store (computing nothing); the simulator
# half is kept beside it, in results/paper-planners/simulator/.
#   python -m fml sweep params/sweeps/paper-planners.yaml --estimate
name: paper-planners
tasks: [CartPole-v1, fml/AcrobotHeight-v1, Pendulum-v1]
agents:
  dfm:
    - {fit_threads: 1, planner: rhea, budget: 1000, horizon: 40}
    - {fit_threads: 1, planner: rhea, budget: 4000, horizon: 40}
    - {fit_threads: 1, planner: rhea, budget: 16000, horizon: 40}
    - {fit_threads: 1, planner: random_shooting, budget: 1000, horizon: 40}
    - {fit_threads: 1, planner: random_shooting, budget: 4000, horizon: 40}
    - {fit_threads: 1, planner: random_shooting, budget: 16000, horizon: 40}
    - {fit_threads: 1, planner: cem, budget: 1000, horizon: 40}
    - {fit_threads: 1, planner: cem, budget: 4000, horizon: 40}
    - {fit_threads: 1, planner: cem, budget: 16000, horizon: 40}
    - {fit_threads: 1, planner: mcts, budget: 1000}
    - {fit_threads: 1, planner: mcts, budget: 4000}
    - {fit_threads: 1, planner: mcts, budget: 16000}
    - {fit_threads: 1, planner: mppi, budget: 1000, horizon: 40}
    - {fit_threads: 1, planner: mppi, budget: 4000, horizon: 40}
    - {fit_threads: 1, planner: mppi, budget: 16000, horizon: 40}
seeds: [0, 1, 2]
steps: 20000
store: results/paper-planners
skip_incompatible: true
