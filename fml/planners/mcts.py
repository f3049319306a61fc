"""Open-loop Monte Carlo Tree Search with UCT (Kocsis & Szepesvari 2006), for discrete actions.

The tree is over action *sequences* from the current state (open loop: a node is the sequence of
actions that leads to it, re-simulated through the model from the root each time). Each simulation
selects children by UCB1 on min-max normalised values, expands one untried action, continues with
``rollout_length`` uniformly random actions, and backs up discounted returns. The tree's depth is
not fixed: it grows where the search spends its budget (optionally capped by ``max_depth``).

Budget: exactly ``budget`` model steps per decision (the last simulation is cut to fit). The plan
returned is the most-visited path from the root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fml.types import ActionSpec, ForwardModel, History, Plan


@dataclass(frozen=True)
class MCTSConfig:
    """Hyperparameters of open-loop UCT."""

    budget: int = 4000
    """Model steps per decision (the paper's RHEA spends 100 x 40 = 4000)."""
    rollout_length: int = 10
    """Random actions simulated after the tree's leaf in each simulation."""
    exploration: float = 1.0
    """UCB1 exploration constant (values are min-max normalised to [0, 1])."""
    discount: float = 0.9
    """Discount of predicted rewards."""
    max_depth: int = 0
    """Cap on the tree's depth; 0: none."""

    def __post_init__(self) -> None:
        if self.budget < 1:
            raise ValueError(f"budget must be >= 1, got {self.budget}")
        if self.rollout_length < 0:
            raise ValueError(f"rollout_length must be >= 0, got {self.rollout_length}")
        if self.exploration < 0:
            raise ValueError(f"exploration must be >= 0, got {self.exploration}")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"discount must be in (0, 1], got {self.discount}")
        if self.max_depth < 0:
            raise ValueError(f"max_depth must be >= 0, got {self.max_depth}")


class _Node:
    __slots__ = ("children", "n", "w")

    def __init__(self) -> None:
        self.children: dict[int, _Node] = {}
        self.n = 0
        self.w = 0.0

    @property
    def q(self) -> float:
        return self.w / self.n if self.n else 0.0


class MCTS:
    """Open-loop UCT over a forward model's ``rollout``."""

    def __init__(self, spec: ActionSpec, config: MCTSConfig | None = None):
        if not spec.discrete:
            raise ValueError("MCTS needs a discrete action space")
        self.spec = spec
        self.config = config or MCTSConfig()

    def reset(self) -> None:
        pass

    def _select(self, root: _Node, rng, lo: float, hi: float) -> tuple[list[_Node], list[int]]:
        c, n_act = self.config, self.spec.n
        nodes: list[_Node] = [root]
        actions: list[int] = []
        node = root
        while True:
            if c.max_depth and len(actions) >= c.max_depth:
                return nodes, actions
            untried = [a for a in range(n_act) if a not in node.children]
            if untried:
                a = int(untried[rng.integers(len(untried))])
                child = _Node()
                node.children[a] = child
                return nodes + [child], actions + [a]
            log_n = math.log(node.n)
            span = hi - lo

            def ucb(item, log_n=log_n, span=span):
                ch = item[1]
                q = (ch.q - lo) / span if span > 0 else 0.5
                return q + c.exploration * math.sqrt(log_n / ch.n)

            a, node = max(node.children.items(), key=ucb)
            nodes.append(node)
            actions.append(a)

    def plan(self, model: ForwardModel, history: History, rng: np.random.Generator) -> Plan:
        c = self.config
        root = _Node()
        used = 0
        lo, hi = math.inf, -math.inf
        while used < c.budget:
            nodes, path = self._select(root, rng, lo, hi)
            left = c.budget - used
            tail = rng.integers(0, self.spec.n, size=c.rollout_length).tolist()
            seq = (path + tail)[:left]
            if not seq:  # max_depth reached at the root with no rollout: nothing to simulate
                break
            rewards = model.rollout(history, np.asarray(seq, float).reshape(1, -1, 1)).rewards[0]
            rewards = np.where(np.isfinite(rewards), rewards, -1e12)  # NaN/inf: worst, not chosen
            used += len(seq)
            # G[d] = discounted return from step d on
            g = np.zeros(len(seq) + 1)
            for k in range(len(seq) - 1, -1, -1):
                g[k] = rewards[k] + c.discount * g[k + 1]
            root.n += 1
            for depth, node in enumerate(nodes[1:]):
                if depth >= len(seq):
                    break
                node.n += 1
                node.w += g[depth]
                lo, hi = min(lo, node.q), max(hi, node.q)
        # the most visited path
        actions, node = [], root
        while node.children:
            a, nxt = max(node.children.items(), key=lambda kv: (kv[1].n, kv[1].q))
            if nxt.n == 0:
                break
            actions.append(a)
            node = nxt
        if not actions:
            actions = [int(rng.integers(self.spec.n))]
        best_first = root.children.get(actions[0])
        score = best_first.q if best_first is not None else -np.inf
        plan = np.asarray(actions, dtype=np.float64).reshape(-1, 1)
        return Plan(plan, float(score), used)
