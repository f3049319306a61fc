"""dfm_plus learns CartPole past a bar the faithful agent does not reach at the same budget, on a
fixed seed (its own file: the longest learning test, so that pytest-xdist can put it beside the
others).

The bar comes from the tuning runs (docs/beyond-the-paper.md): at 5,000 steps the mean of the
last 10 training episodes on seed 101 is 435.5 for the discrete preset (a fitted value at the
horizon's end, refit every 250 steps; params/sweeps/beyond-value-probes.yaml) and 246.2 for the
faithful agent (params/sweeps/beyond-tuning.yaml); seeds 100 and 102 give 398.5 against 383.1
and 442.2 against 309.9.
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
