"""dfm_plus learns CartPole past a bar the faithful agent does not reach at the same budget, on a
fixed seed (its own file: the longest learning test, so that pytest-xdist can put it beside the
others).

The bar comes from the tuning slice (params/sweeps/beyond-tuning.yaml, docs/beyond-the-paper.md):
at 5,000 steps the mean of the last 10 training episodes on seed 101 is 461.3 for the discrete
preset (a fitted value at the horizon's end) and 246.2 for the faithful agent; seeds 100 and 102
give 417.7 against 383.1 and 435.4 against 309.9.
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
