"""SB3's DQN with the original keras-rl agent's choices: Boltzmann exploration, double-Q targets,
squared-error loss, no gradient clipping (each an option; SB3's own behaviour is the other value).

Imported only when a DQN is built (it loads stable-baselines3 and torch).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3 import DQN


class OriginalDQN(DQN):
    """:class:`stable_baselines3.DQN` plus keras-rl's choices, given by keyword.

    ``boltzmann``: act by sampling softmax(Q / ``boltzmann_tau``) with ``boltzmann_rng`` when not
    deterministic (SB3: epsilon-greedy); ``double_q``: pick the next action with the online net
    and value it with the target net; ``loss``: ``"mse"`` (keras-rl with ``delta_clip=inf``) or
    SB3's ``"huber"``. Every other argument is SB3's. Logs ``train/loss`` and
    ``train/n_updates`` as :meth:`DQN.train` does.
    """

    def __init__(
        self,
        *args: Any,
        boltzmann: bool = True,
        boltzmann_tau: float = 1.0,
        boltzmann_rng: np.random.Generator | None = None,
        double_q: bool = True,
        loss: Literal["mse", "huber"] = "mse",
        **kwargs: Any,
    ) -> None:
        if boltzmann and boltzmann_rng is None:
            raise ValueError("Boltzmann exploration needs a boltzmann_rng (a seeded Generator)")
        if boltzmann_tau <= 0:
            raise ValueError(f"boltzmann_tau must be > 0, got {boltzmann_tau}")
        self.boltzmann = boltzmann
        self.boltzmann_tau = boltzmann_tau
        self.boltzmann_rng = boltzmann_rng
        self.double_q = double_q
        self.loss_kind = loss
        super().__init__(*args, **kwargs)

    lean: bool = True
    """Skip work that is not the algorithm (same results, bit for bit): the soft target update
    with torch's multi-tensor ops over cached parameter lists instead of SB3's per-tensor loop
    that walks the modules every step. ``False``: SB3's own ``_on_step``."""

    def _param_lists(self) -> tuple[list, list]:
        key = (id(self.q_net), id(self.q_net_target))
        cache = getattr(self, "_lean_cache", None)
        if cache is None or cache[0] != key:
            cache = (key, list(self.q_net.parameters()), list(self.q_net_target.parameters()))
            self._lean_cache = cache
        return cache[1], cache[2]

    def _on_step(self) -> None:
        if not self.lean:
            return super()._on_step()
        self._n_calls += 1
        if self._n_calls % max(self.target_update_interval // self.n_envs, 1) == 0:
            online, target = self._param_lists()
            with th.no_grad():  # SB3's polyak_update: target * (1 - tau), then + tau * online
                th._foreach_mul_(target, 1 - self.tau)
                th._foreach_add_(target, online, alpha=self.tau)
            from stable_baselines3.common.utils import polyak_update

            polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self.exploration_rate = self.exploration_schedule(self._current_progress_remaining)
        self.logger.record("rollout/exploration_rate", self.exploration_rate)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        if deterministic or not self.boltzmann:
            return super().predict(observation, state, episode_start, deterministic)
        from fml.agents.torch_utils import boltzmann

        assert self.boltzmann_rng is not None
        obs_t, vectorized = self.policy.obs_to_tensor(observation)
        with th.no_grad():
            q = self.q_net(obs_t).cpu().numpy().astype(np.float64)
        actions = np.array([boltzmann(row, self.boltzmann_tau, self.boltzmann_rng) for row in q])
        return (actions if vectorized else actions[0]), state

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        assert self.replay_buffer is not None
        losses = []
        for _ in range(gradient_steps):
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            with th.no_grad():
                q_next_target = self.q_net_target(batch.next_observations)
                if self.double_q:  # pick with the online net, value with the target net
                    pick = self.q_net(batch.next_observations).argmax(dim=1, keepdim=True)
                    q_next = th.gather(q_next_target, 1, pick)
                else:
                    q_next = q_next_target.max(dim=1, keepdim=True).values
                target = batch.rewards + (1 - batch.dones) * self.gamma * q_next
            q = th.gather(self.q_net(batch.observations), 1, batch.actions.long())
            if self.loss_kind == "mse":
                loss = F.mse_loss(q, target)
            else:
                loss = F.smooth_l1_loss(q, target)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            if self.max_grad_norm and np.isfinite(self.max_grad_norm):
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(np.mean(losses)))
