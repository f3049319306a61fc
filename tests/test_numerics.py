"""fml.numerics: the C library's results, element by element, whatever numpy's SIMD does."""

import math

import numpy as np

from fml import numerics
from fml.planners.base import discounted_scores


def _inputs(n=20_000, seed=0):
    return np.random.default_rng(seed).uniform(-10, 10, n)


def test_each_value_is_the_c_librarys():
    x = _inputs()
    a = np.abs(x) + 1e-3
    assert numerics.powers(0.9, 40).tolist() == [math.pow(0.9, k) for k in range(40)]
    assert numerics.exp(x / 3).tolist() == [math.exp(v / 3) for v in x]
    assert numerics.power(a, 1.37).tolist() == [math.pow(v, 1.37) for v in a]
    assert numerics.atan2(x, 1.3).tolist() == [math.atan2(v, 1.3) for v in x]
    assert numerics.exp(np.array([-np.inf, 0.0])).tolist() == [0.0, 1.0]
    assert numerics.exp(np.zeros((2, 3))).shape == (2, 3)


def test_power_keeps_numpys_exact_shortcuts():
    # numpy turns these exponents into exact operations before any SIMD routine, on every CPU
    a = np.abs(_inputs(5_000)) + 1e-3
    for e, want in [(-1.0, 1.0 / a), (0.0, np.ones_like(a)), (0.5, np.sqrt(a)), (1.0, a),
                    (2.0, a * a)]:  # fmt: skip
        assert numerics.power(a, e).tolist() == want.tolist(), e
        assert (a**e).tolist() == want.tolist(), e


def test_plan_scores_weigh_rewards_by_the_c_librarys_powers():
    rewards = np.random.default_rng(1).normal(size=(64, 40))
    want = rewards @ np.array([math.pow(0.9, k) for k in range(40)])
    assert discounted_scores(rewards, 0.9).tolist() == want.tolist()
