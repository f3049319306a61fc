"""The decomposed forward model: targets, memory, action kinds, episode ends."""

import numpy as np
import pytest

from fml.models import DecomposedForwardModel, ModelConfig
from fml.types import History


def _feed(model, states, actions, rewards, terminated_last=False):
    """Add one episode (states s0..sT, actions a0..aT-1) the way the agent does; return the
    episode's first window."""
    m, A = model.memory, model.act_dim
    first = w = History.start(np.asarray(states[0], float), m, A)
    T = len(actions)
    for t in range(T):
        a = np.asarray(actions[t], float).reshape(A)
        x = np.concatenate([w.obs[0].ravel(), w.act[0].ravel(), a])
        ended = t == T - 1
        model.add(x, np.asarray(states[t], float), np.asarray(states[t + 1], float), rewards[t],
                  terminated=ended and terminated_last, ended=ended)  # fmt: skip
        w = w.slide(a[None], np.asarray(states[t + 1], float)[None])
    return first


@pytest.mark.parametrize("memory", [1, 2, 3])
@pytest.mark.parametrize("target", ["delta", "absolute"])
@pytest.mark.parametrize("compiled", [True, False])
def test_hand_checkable_integrator(memory, target, compiled):
    # s' = s + a with a in {0, 1}; reward = s'. A fully grown tree reproduces seen transitions.
    cfg = ModelConfig(memory=memory, target=target, termination="none", compiled=compiled)
    model = DecomposedForwardModel(1, 1, cfg, np.random.default_rng(0))
    plan = [1, 1, 0, 1]
    states = [[0.0], [1.0], [2.0], [2.0], [3.0]]
    hist = _feed(model, states, plan, rewards=[1.0, 2.0, 2.0, 3.0])
    _feed(model, [[5.0], [5.0], [6.0]], [0, 1], rewards=[5.0, 6.0])  # other data
    model.fit()
    assert (model.packed is not None) == compiled
    roll = model.rollout(hist, np.array(plan, float).reshape(1, 4, 1))
    np.testing.assert_array_equal(roll.states[0, :, 0], [1, 2, 2, 3])
    np.testing.assert_array_equal(roll.rewards[0], [1, 2, 2, 3])
    assert not roll.terminated.any()
    assert model.n_features == memory * 2
    # the second transition is 1 -> 2: change 1, next value 2
    assert model.Y[1, 0] == (1.0 if target == "delta" else 2.0)


def test_reward_zero_labels_the_ending_step_zero():
    model = DecomposedForwardModel(1, 1, ModelConfig(), np.random.default_rng(0))
    _feed(model, [[0.0], [1.0], [2.0]], [1, 1], rewards=[1.0, 1.0])
    assert model.Y[:, 1].tolist() == [1.0, 0.0]
    assert model.n_targets == 2  # no termination model


@pytest.mark.parametrize("compiled", [True, False])
def test_learned_termination_is_absorbing_with_zero_reward(compiled):
    cfg = ModelConfig(memory=1, termination="learned", compiled=compiled)
    model = DecomposedForwardModel(1, 1, cfg, np.random.default_rng(0))
    # from 0, action 1 thrice: terminates on reaching 3
    hist = _feed(
        model, [[0.0], [1.0], [2.0], [3.0]], [1, 1, 1], [1.0, 1.0, 1.0], terminated_last=True
    )
    _feed(model, [[0.0], [0.0], [0.0]], [0, 0], [0.5, 0.5])
    model.fit()
    assert model.Y[2, 1] == 1.0  # real reward kept as the target when termination is learned
    roll = model.rollout(hist, np.ones((1, 5, 1)))
    assert roll.terminated[0].tolist() == [False, False, True, True, True]
    np.testing.assert_array_equal(roll.rewards[0], [1, 1, 1, 0, 0])
    np.testing.assert_array_equal(roll.states[0, :, 0], [1, 2, 3, 3, 3])


def test_box_actions_shapes_and_batched_history():
    cfg = ModelConfig(memory=2)
    D, A = 3, 2
    model = DecomposedForwardModel(D, A, cfg, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    states = rng.normal(size=(51, D))
    actions = rng.uniform(-1, 1, size=(50, A))
    _feed(model, states, actions, rewards=list(rng.normal(size=50)))
    model.fit()
    pop, H = 7, 9
    plans = rng.uniform(-1, 1, size=(pop, H, A))
    h1 = History(rng.normal(size=(1, 2, D)), rng.normal(size=(1, 1, A)))
    roll = model.rollout(h1, plans)
    assert roll.states.shape == (pop, H, D)
    assert roll.rewards.shape == (pop, H) and roll.terminated.shape == (pop, H)
    # a batched history of pop identical rows gives the same result
    roll2 = model.rollout(h1.repeat(pop), plans)
    np.testing.assert_array_equal(roll.states, roll2.states)


def test_any_sklearn_regressor_falls_back_to_predict():
    model = DecomposedForwardModel(2, 1, ModelConfig(regressor="ridge"), np.random.default_rng(0))
    rng = np.random.default_rng(0)
    s = rng.normal(size=(41, 2))
    _feed(model, s, rng.integers(0, 2, size=40), list(rng.normal(size=40)))
    model.fit()
    assert model.packed is None
    assert model.rollout(
        History(s[None, :2], np.zeros((1, 1, 1))), np.ones((4, 5, 1))
    ).states.shape == (4, 5, 2)


def test_refits_are_seeded_and_repeatable():
    def fitted(seed):
        model = DecomposedForwardModel(2, 1, ModelConfig(), np.random.default_rng(seed))
        rng = np.random.default_rng(0)
        s = np.round(rng.normal(size=(301, 2)), 1)  # ties between features
        _feed(model, s, rng.integers(0, 2, size=300), list(rng.normal(size=300)))
        model.fit()
        return model

    a, b = fitted(0), fitted(0)
    np.testing.assert_array_equal(a.packed.nodes, b.packed.nodes)
    np.testing.assert_array_equal(a.packed.value, b.packed.value)


def test_refits_over_threads_equal_sequential_refits():
    """The trees of a refit grow in parallel threads from shared sorted inputs: the packed
    model equals the one-thread model at every refit, as the data grows."""
    rng = np.random.default_rng(1)
    s = rng.normal(size=(6001, 3)).astype(np.float32).astype(float)
    acts = rng.integers(0, 2, size=6000)
    rewards = list(rng.normal(size=6000))
    models = [DecomposedForwardModel(3, 1, ModelConfig(fit_threads=t), np.random.default_rng(0))
              for t in (1, 4)]  # fmt: skip
    for start in range(0, 6000, 1500):  # four episodes, a refit after each
        for model in models:
            _feed(model, s[start : start + 1501], acts[start : start + 1500],
                  rewards[start : start + 1500])  # fmt: skip
            model.fit()
        one, many = (m.packed for m in models)
        np.testing.assert_array_equal(one.nodes, many.nodes)
        np.testing.assert_array_equal(one.value, many.value)


def test_a_pickled_model_packs_its_trees_again():
    """Checkpoints pickle the model without its packed trees, and unpickling packs the fitted
    trees again in this version's layout, also when the pickle holds packed trees of another
    layout (a checkpoint written before the layout changed): predictions stay the fitted
    trees' own."""
    import dataclasses
    import pickle

    model = DecomposedForwardModel(2, 1, ModelConfig(), np.random.default_rng(3))
    rng = np.random.default_rng(0)
    s = rng.normal(size=(401, 2))
    _feed(model, s, rng.integers(0, 2, size=400), list(rng.normal(size=400)))
    model.fit()
    X = rng.normal(size=(300, model.n_features))
    want = model.predict_targets(X)
    assert model.__getstate__()["packed"] is None
    again = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(again.packed.nodes, model.packed.nodes)
    np.testing.assert_array_equal(again.predict_targets(X), want)
    old = dict(model.__dict__)  # as an earlier version pickled it: a foreign layout inside
    old["packed"] = dataclasses.replace(model.packed, nodes=model.packed.nodes[::-1].copy())
    restored = DecomposedForwardModel.__new__(DecomposedForwardModel)
    restored.__setstate__(old)
    np.testing.assert_array_equal(restored.predict_targets(X), want)
