"""dfm_plus learns CartPole past a bar the faithful agent does not reach at the same budget, on a
fixed seed (its own file: the longest learning test, so that pytest-xdist can put it beside the
others).

The bar comes from the tuning runs (docs/beyond-the-paper.md): at 5,000 steps the mean of the
last 10 training episodes on seed 101 is 430.8 for the discrete half of version 2 (5 extra trees
with pessimism 1; its runs are the "+ pessimism" variant's of
params/sweeps/beyond-tuning-20k.yaml, whose first 5,000 steps a 5,000-step run repeats) and 246.2
for the faithful agent; seeds 100 and 102 give 454.6 against 383.1 and 336.9 against 309.9.
(Version 1, the value on single trees, gave 435.5 on seed 101.)
"""

import pytest

from fml.experiment.train import prepare, run

SEED, STEPS, BAR = 101, 5000, 400.0


def _last10(agent: str) -> float:
    res = run(prepare(agent, "CartPole-v1", STEPS, SEED, {"fit_threads": 1}))
    done = res.episodes[~res.episodes["cut"]]
    return float(done["return"].tail(10).mean())


@pytest.mark.slow
def test_dfm_plus_learns_cartpole_past_the_faithful_agent():
    plus, faithful = _last10("dfm_plus"), _last10("dfm")
    assert plus >= BAR, plus
    assert faithful < BAR, faithful
