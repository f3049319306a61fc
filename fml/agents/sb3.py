"""stable-baselines3 agents on the study's protocol: DQN (as the original's), PPO and SAC.

- ``dqn``: SB3's DQN configured like the original keras-rl agent (MLP 16-16-16, replay 50k, soft
  target update 1e-2 every step, Adam 1e-3, gamma 0.99, learning from step 10, batch 32), with
  keras-rl's **Boltzmann exploration** (softmax of Q / tau, tau 1), double-Q targets, squared
  error and no gradient clipping (SB3's epsilon-greedy, plain targets, Huber loss and clipping
  are options).
- ``ppo``, ``sac``: today's references. Their per-task hyperparameters live in
  ``fml/data/agents/{ppo,sac}.yaml`` (rl-zoo style), not in code; a field set explicitly wins.

Training runs through the recorder wrapper like every agent; a rollout-based agent that would
overshoot the budget is stopped exactly at it by the wrapper.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cache
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import yaml

from fml.agents.torch_utils import setup_torch
from fml.paths import DATA_DIR
from fml.settings import implementation

_NOT_CHECKPOINTED = ("env", "_vec_normalize_env", "_logger")
"""Model attributes a checkpoint leaves out: the environment chain (restored by replay) and the
logger (rebuilt by ``learn``)."""


class _NoiseWatch:
    """``reset_noise`` of a gSDE policy that first keeps the torch generator's state on its owner
    (a class, not a closure, so that a checkpoint can pickle it)."""

    def __init__(self, owner: Any, draw: Any):
        self.owner, self.draw = owner, draw

    def __getstate__(self) -> dict[str, Any]:
        return {"owner": None, "draw": self.draw}  # the owner re-binds itself on restore

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        import torch as th

        if self.owner is not None:
            self.owner._before_noise = th.get_rng_state()
        return self.draw(*args, **kwargs)


class _SB3Agent:
    """Adapter: the Agent protocol over an SB3 model.

    Checkpoints (:mod:`fml.experiment.checkpoint`) are taken where SB3 starts collecting a
    rollout (``on_rollout_start``: after an update, before the next step), the one point where
    ``learn(..., reset_num_timesteps=False)`` continues exactly: the model's whole state (networks,
    optimisers, replay or rollout buffer, exploration schedule, counters, ``_last_obs``), the
    ``Monitor`` and ``DummyVecEnv`` wrappers' fields, and for gSDE the torch generator's state
    before the rollout's noise draw (which resuming makes again).
    """

    ignores_observations = False
    pause_point: Any = None
    """Called as ``pause_point(None)`` at every rollout start when set (checkpoints)."""

    def __init__(self, env: gym.Env, model: Any):
        self.env = env
        self.model = model
        self._acting_rng = np.random.default_rng(0)
        self._before_noise: Any = None
        self._watch_noise()
        self._multi_tensor()

    def _multi_tensor(self) -> None:
        """Every optimizer of the model on torch's multi-tensor path, without zero_grad's
        wrappers, and the policy without repeated mode switches (same numbers, less Python:
        :func:`fml.agents.torch_utils.multi_tensor`, ``lean_zero_grad``, ``lean_policy``)."""
        from fml.agents.torch_utils import lean_policy, lean_zero_grad, multi_tensor, optimizers_of

        m = self.model
        policy = getattr(m, "policy", None)
        optimizers = optimizers_of(m, policy, getattr(policy, "actor", None),
                                   getattr(policy, "critic", None))  # fmt: skip
        multi_tensor(*optimizers)
        lean_zero_grad(*optimizers)
        lean_policy(policy)

    def _watch_noise(self) -> None:
        """Keep the torch generator's state before each gSDE noise draw (see the class doc)."""
        policy = getattr(self.model, "policy", None)
        if policy is None or not getattr(self.model, "use_sde", False):
            return
        actor = getattr(self.model, "actor", None)
        target = actor if actor is not None else policy
        draw = target.reset_noise
        if isinstance(draw, _NoiseWatch):  # restored from a checkpoint: watch for this agent
            draw = draw.draw
        target.reset_noise = _NoiseWatch(self, draw)

    def learn(
        self, total_timesteps: int, callback: Any = None, start_obs: np.ndarray | None = None
    ):
        """Train for ``total_timesteps`` steps (progress is shown by the protocol's recorder);
        ``start_obs`` not None: continue a restored checkpoint (the model keeps its own)."""
        from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ConvertCallback

        agent = self

        class _Pause(BaseCallback):
            def _on_rollout_start(self) -> None:
                if agent.pause_point is not None:
                    agent.pause_point(None)

            def _on_step(self) -> bool:
                return True

        cbs: Any = callback
        if callback is not None and not isinstance(callback, BaseCallback):
            cbs = callback = ConvertCallback(callback)  # SB3's own rule for a plain function
        if self.pause_point is not None:
            cbs = CallbackList([_Pause()] + ([callback] if callback is not None else []))
        from fml.agents.torch_utils import no_distribution_checks

        with no_distribution_checks():
            self.model.learn(total_timesteps=int(total_timesteps), callback=cbs,
                             reset_num_timesteps=start_obs is None)  # fmt: skip
        return self

    def checkpoint_state(self) -> dict[str, Any]:
        venv = self.model.env
        monitor = venv.envs[0]
        return {
            "model": {k: v for k, v in vars(self.model).items() if k not in _NOT_CHECKPOINTED},
            "venv": {k: v for k, v in vars(venv).items() if k != "envs"},
            "monitor": {k: v for k, v in vars(monitor).items() if k != "env"},
            "acting_rng": self._acting_rng, "before_noise": self._before_noise,
        }  # fmt: skip

    def restore_checkpoint(self, state: dict[str, Any]) -> _SB3Agent:
        vars(self.model).update(state["model"])
        vars(self.model.env).update(state["venv"])
        vars(self.model.env.envs[0]).update(state["monitor"])
        self._acting_rng = state["acting_rng"]
        self._before_noise = state["before_noise"]
        self._watch_noise()
        self._multi_tensor()
        return self

    def rewind_noise(self) -> None:
        """After restoring the global generators: put torch's back to before the rollout's noise
        draw, which ``learn`` makes again on resuming (gSDE only)."""
        if self._before_noise is not None:
            import torch as th

            th.set_rng_state(self._before_noise)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """SB3's own ``predict``. A stochastic call draws from generators of its own: the global
        numpy and torch states SB3 samples from are restored afterwards, and DQN's Boltzmann
        sampling uses an acting generator, so training is never disturbed."""
        if deterministic:
            return self.model.predict(observation, state, episode_start, deterministic)
        import torch as th

        np_state = np.random.get_state()  # noqa: NPY002 (SB3 draws from the global state)
        swap = hasattr(self.model, "boltzmann_rng")
        if swap:
            train_rng, self.model.boltzmann_rng = self.model.boltzmann_rng, self._acting_rng
        try:
            with th.random.fork_rng(devices=[]):
                th.manual_seed(int(self._acting_rng.integers(0, 2**31 - 1)))
                return self.model.predict(observation, state, episode_start, deterministic)
        finally:
            np.random.set_state(np_state)  # noqa: NPY002
            if swap:
                self.model.boltzmann_rng = train_rng


# -- DQN ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DQNConfig:
    """Hyperparameters of DQN (defaults: the original's keras-rl agent)."""

    net_arch: tuple[int, ...] = (16, 16, 16)
    """Hidden layers of the Q-network."""
    buffer_size: int = 50_000
    """Replay memory size."""
    learning_starts: int = 10
    """Steps of random actions before learning."""
    batch_size: int = 32
    """Minibatch size."""
    tau: float = 0.01
    """Soft target update rate."""
    target_update_interval: int = 1
    """Steps between target updates."""
    learning_rate: float = 1e-3
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount factor."""
    train_freq: int = 1
    """Steps between gradient steps."""
    double_q: bool = True
    """Double-Q targets (keras-rl's default; SB3's DQN has none)."""
    loss: Literal["mse", "huber"] = "mse"
    """Squared error (keras-rl with delta_clip=inf) or SB3's Huber loss."""
    max_grad_norm: float = 0.0
    """Gradient-norm clip; 0: none (keras-rl), SB3 uses 10."""
    exploration: Literal["boltzmann", "epsilon"] = "boltzmann"
    """Boltzmann (softmax of Q / tau; the original's) or SB3's epsilon-greedy."""
    boltzmann_tau: float = 1.0
    """Temperature of the Boltzmann policy."""
    exploration_fraction: float = 0.1
    """Epsilon-greedy: share of training over which epsilon decays."""
    exploration_final_eps: float = 0.05
    """Epsilon-greedy: final epsilon."""
    torch_threads: int = implementation(1)
    """CPU threads for torch."""

    def __post_init__(self) -> None:
        if self.boltzmann_tau <= 0:
            raise ValueError(f"boltzmann_tau must be > 0, got {self.boltzmann_tau}")


def make_dqn(env: gym.Env, rng: np.random.Generator, config: DQNConfig) -> _SB3Agent:
    from fml.agents.dqn import OriginalDQN

    seed = setup_torch(rng, config.torch_threads)
    boltz = config.exploration == "boltzmann"
    model = OriginalDQN(
        "MlpPolicy", env, learning_rate=config.learning_rate, buffer_size=config.buffer_size,
        learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
        gamma=config.gamma, train_freq=config.train_freq, gradient_steps=1,
        target_update_interval=config.target_update_interval,
        exploration_fraction=config.exploration_fraction,
        exploration_initial_eps=0.0 if boltz else 1.0,
        exploration_final_eps=0.0 if boltz else config.exploration_final_eps,
        max_grad_norm=config.max_grad_norm or float("inf"),
        policy_kwargs={"net_arch": list(config.net_arch)}, seed=seed, device="cpu", verbose=0,
        boltzmann=boltz, boltzmann_tau=config.boltzmann_tau,
        boltzmann_rng=np.random.default_rng(int(rng.integers(0, 2**31 - 1))),
        double_q=config.double_q, loss=config.loss,
    )  # fmt: skip
    return _SB3Agent(env, model)


# -- PPO and SAC: hyperparameters from params files -------------------------------------------------
@cache
def zoo(algo: str) -> dict[str, dict]:
    """Per-task hyperparameters of ``algo`` from ``fml/data/agents/<algo>.yaml`` (package data)."""
    path = DATA_DIR / "agents" / f"{algo}.yaml"
    return yaml.safe_load(path.read_text()) or {}


def _resolve(algo: str, task: str, config: Any) -> dict[str, Any]:
    """Explicit config fields win over the task's params-file entry; None means 'not set'."""
    table = zoo(algo)
    base = dict(table.get("default") or {})
    base.update(table.get(task) or {})
    out = {}
    for f in fields(config):
        if f.name == "torch_threads":
            continue
        v = getattr(config, f.name)
        if v is None:
            v = base.get(f.name)
        if v is not None:
            out[f.name] = v
    unknown = set(base) - {f.name for f in fields(config)}
    if unknown:
        raise ValueError(f"fml/data/agents/{algo}.yaml [{task}]: unknown keys {sorted(unknown)}")
    if "net_arch" in out:
        out["policy_kwargs"] = {"net_arch": list(out.pop("net_arch"))}
    return out


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters; None: from ``fml/data/agents/ppo.yaml`` for the task, else SB3's."""

    n_steps: int | None = None
    """Rollout length per update."""
    batch_size: int | None = None
    """Minibatch size."""
    n_epochs: int | None = None
    """Optimisation epochs per update."""
    gamma: float | None = None
    """Discount factor."""
    gae_lambda: float | None = None
    """GAE lambda."""
    ent_coef: float | None = None
    """Entropy bonus."""
    learning_rate: float | None = None
    """Adam learning rate (constant)."""
    clip_range: float | None = None
    """PPO clip range."""
    use_sde: bool | None = None
    """State-dependent exploration (box actions)."""
    sde_sample_freq: int | None = None
    """Resample the SDE noise every n steps."""
    net_arch: tuple[int, ...] | None = None
    """Hidden layers of policy and value networks."""
    torch_threads: int = implementation(1)
    """CPU threads for torch."""


@dataclass(frozen=True)
class SACConfig:
    """SAC hyperparameters; None: from ``fml/data/agents/sac.yaml`` for the task, else SB3's."""

    learning_rate: float | None = None
    """Adam learning rate."""
    buffer_size: int | None = None
    """Replay memory size."""
    learning_starts: int | None = None
    """Steps of random actions before learning."""
    batch_size: int | None = None
    """Minibatch size."""
    tau: float | None = None
    """Soft target update rate."""
    gamma: float | None = None
    """Discount factor."""
    train_freq: int | None = None
    """Steps between updates."""
    net_arch: tuple[int, ...] | None = None
    """Hidden layers of actor and critics."""
    torch_threads: int = implementation(1)
    """CPU threads for torch."""


def _task(env: gym.Env) -> str:
    return env.spec.id if env.spec else ""


def make_ppo(env: gym.Env, rng: np.random.Generator, config: PPOConfig) -> _SB3Agent:
    from stable_baselines3 import PPO

    seed = setup_torch(rng, config.torch_threads)
    kwargs = _resolve("ppo", _task(env), config)
    return _SB3Agent(env, PPO("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs))


def make_sac(env: gym.Env, rng: np.random.Generator, config: SACConfig) -> _SB3Agent:
    from stable_baselines3 import SAC

    seed = setup_torch(rng, config.torch_threads)
    kwargs = _resolve("sac", _task(env), config)
    return _SB3Agent(env, SAC("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs))


def identity_of(algo: str):
    """The run-identity hook of ``algo``: its hyperparameters as resolved for the task."""

    def hook(config: Any, task: str) -> dict[str, Any]:
        return _resolve(algo, task, config)

    return hook
