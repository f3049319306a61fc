"""Each baseline learns: a fixed seed, a small budget, a threshold met with margin.

Observed on this machine (seed 0, last-10 mean): DQN 261, Sarsa 72 (seed 1: 169), CEM (linear
policy) 65 (seed 1: 54), PPO 173, all against the random agent's ~23 on CartPole; SAC -249 on
Pendulum (random ~ -1200); NAF -3.7 on a 1-D point task (random ~ -20; seeds 1, 2: -3.7, -3.6).
The faithful CEM and NAF settings learn too slowly for a test budget (as in the original, whose
NAF stayed near random for 10k Pendulum steps), so those two are tested on settings stated below.
"""

import sys
from pathlib import Path

import pytest

from fml.experiment import train

sys.path.insert(0, str(Path(__file__).parent))
import toy_envs  # noqa: E402,F401  (registers fml-test/Point1D-v0)

pytestmark = pytest.mark.slow


def last10(df):
    return df[~df["cut"]]["return"].tail(10).mean()


@pytest.fixture(scope="module")
def random_cartpole():
    return last10(train("random", "CartPole-v1", 10_000, seed=0))


def test_dqn_learns_cartpole(random_cartpole):
    assert random_cartpole < 30
    assert last10(train("dqn", "CartPole-v1", 10_000, seed=0)) >= 120


def test_sarsa_learns_cartpole(random_cartpole):
    assert last10(train("sarsa", "CartPole-v1", 10_000, seed=0)) >= 45 > random_cartpole


def test_cem_learns_cartpole_with_a_linear_policy(random_cartpole):
    params = {"net_arch": [], "train_interval": 10, "elite_fraction": 0.2}
    assert (
        last10(train("cem", "CartPole-v1", 20_000, seed=0, params=params)) >= 40 > random_cartpole
    )


def test_ppo_learns_cartpole(random_cartpole):
    assert last10(train("ppo", "CartPole-v1", 10_000, seed=0)) >= 80


def test_sac_learns_pendulum():
    rand = last10(train("random", "Pendulum-v1", 5_000, seed=0))
    got = last10(train("sac", "Pendulum-v1", 5_000, seed=0, params={"net_arch": [64, 64]}))
    assert rand < -900 and got >= -600


def test_naf_learns_a_point_task():
    rand = last10(train("random", "fml-test/Point1D-v0", 3_000, seed=0))
    params = {"reward_scale": 1.0, "ou_dt": 1.0, "target_tau": 0.01}
    got = last10(train("naf", "fml-test/Point1D-v0", 3_000, seed=0, params=params))
    assert rand < -15 and got >= -8
