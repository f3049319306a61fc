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


@pytest.mark.parametrize("regressor", ["tree", "extra_trees"])
@pytest.mark.parametrize("target", ["delta", "absolute"])
def test_reward_from_the_transition_reads_the_predicted_change(regressor, target):
    """reward_from="transition": the reward's regressor is fitted on the inputs and the step's
    recorded change of state, and a rollout feeds it the change just predicted: the compiled
    kernel against sklearn's own predict on those inputs, step by step (the members' mean and
    each plan's member alike); the states are the plain model's, bit for bit."""
    import copy
    import dataclasses
    import pickle

    from fml.agents import make_agent
    from fml.envs import make_env
    from fml.models import trees

    params = {"population": 10, "horizon": 5, "regressor": regressor, "target": target,
              "regressor_params": {"n_estimators": 3} if regressor != "tree" else {}}  # fmt: skip
    env = make_env("Pendulum-v1", seed=0)
    agent = make_agent("dfm", env, 0, {**params, "reward_from": "transition"})
    env.reset(seed=0)
    agent.learn(300)
    model = agent.model
    plain = copy.deepcopy(model)  # the same rows and seeds, the reward from the state
    plain.config = dataclasses.replace(model.config, reward_from="state")
    plain.fit()
    D, n = model.obs_dim, model.n_features
    assert model.estimators[D].n_features_in_ == n + D
    assert plain.estimators[D].n_features_in_ == n
    m = model.memory
    now = model.X[:, (m - 1) * D : m * D]  # each row's state before the step
    want = model.Y[:, :D] if target == "delta" else model.Y[:, :D] - now
    np.testing.assert_array_equal(model.changes(model.X, model.Y), want)
    plans = agent.spec.sample(np.random.default_rng(3), (13, 6))
    hist = agent.history().repeat(13)
    roll = model.rollout(hist, plans)
    np.testing.assert_array_equal(roll.states, plain.rollout(hist, plans).states)
    # by hand: at each step the state's prediction, then the reward from the change it makes
    slow = model._rollout_predict(hist, plans)
    np.testing.assert_allclose(slow.states, roll.states, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(slow.rewards, roll.rewards, rtol=1e-12, atol=1e-12)
    X0 = np.concatenate([hist.obs.reshape(13, -1), hist.act.reshape(13, -1), plans[:, 0]], axis=1)
    before = hist.obs[:, -1]
    wide = np.concatenate([X0, roll.states[:, 0] - before], axis=1)
    np.testing.assert_allclose(roll.rewards[:, 0], model.estimators[D].predict(wide),
                               rtol=1e-12, atol=1e-12)  # fmt: skip
    assert not np.allclose(roll.rewards, plain.rollout(hist, plans).rewards)
    again = pickle.loads(pickle.dumps(model))  # a checkpoint grows the trees again, the same
    np.testing.assert_array_equal(again.rollout(hist, plans).rewards, roll.rewards)
    if regressor != "tree":  # trajectory sampling: each plan's member, the same way
        members = np.arange(13)
        args = dict(absolute=target == "absolute", reward_target=D, term_target=-1)
        s, r, _, _ = trees.rollout(model.packed, hist.obs, hist.act, plans, members=members,
                                   reward_after=True, **args)  # fmt: skip
        sm = model._rollout_predict(hist, plans, members=members)
        np.testing.assert_allclose(sm.states, s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sm.rewards, r, rtol=1e-12, atol=1e-12)


def test_refitted_grows_the_same_trees_on_the_rows_last_fitted_and_leaves_the_model():
    """model.refitted(config): the same rows and seeds, fitted on the first fitted_on rows; with
    the model's own config it predicts as the model does, bit for bit, though rows were added
    since its last refit; another config changes only what it sets."""
    import dataclasses

    model = DecomposedForwardModel(2, 1, ModelConfig(), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for _ in range(3):
        s = rng.normal(size=(6, 2)).cumsum(axis=0)
        _feed(model, s, rng.integers(0, 2, size=(5, 1)), rewards=list(rng.normal(size=5)))
    model.fit()
    _feed(model, rng.normal(size=(4, 2)), [[1], [0], [1]], rewards=[1.0, 2.0, 3.0])  # not fitted
    assert model.n == model.fitted_on + 3
    X = rng.normal(size=(7, model.n_features))
    same = model.refitted(model.config)
    np.testing.assert_array_equal(same.predict_targets(X), model.predict_targets(X))
    assert same.n == model.n and same.fitted_on == model.fitted_on
    other = model.refitted(dataclasses.replace(model.config, reward_from="transition"))
    assert model.config.reward_from == "state" and model.estimators[2].n_features_in_ == 6
    np.testing.assert_array_equal(other.predict_targets(X)[:, :2], model.predict_targets(X)[:, :2])
    assert other.estimators[2].n_features_in_ == 6 + 2
