"""Checkpoints that travel: DFM models pickled as rows (trees grown again on load, checked by
digest), and ``fml carry`` saving unfinished runs' checkpoints into the store and back."""

from __future__ import annotations

import pickle
import shutil

import numpy as np
import pandas as pd
import pytest
from interrupt import interrupted

from fml.experiment import carry, checkpoint
from fml.experiment.checkpoint import Checkpointing
from fml.experiment.train import prepare, run
from fml.models import DecomposedForwardModel
from fml.models import decomposed as dec
from fml.models.decomposed import ModelConfig

FIELDS = ("left", "right", "feature", "threshold", "impurity", "n_node_samples", "value")


def _model(n: int, extra: int = 30, **config) -> DecomposedForwardModel:
    rng = np.random.default_rng(0)
    m = DecomposedForwardModel(3, 1, ModelConfig(**config), np.random.default_rng(1))
    obs = rng.normal(size=(n + extra, 3)).astype(np.float32).astype(np.float64)
    for i in range(n + extra):
        x = np.r_[obs[i], obs[i - 1], rng.integers(0, 2), rng.integers(0, 2)]
        m.add(x, obs[i], obs[i] + 0.1 * rng.normal(size=3), float(rng.normal()), False, False)
        if i == n - 1:
            m.fit()
    return m


def test_a_model_pickles_its_rows_and_grows_the_same_trees_again():
    m = _model(3000)
    assert m.n == 3030 and m.fitted_on == 3000 and m._X.shape[0] == 4096
    blob = pickle.dumps(m)
    back = pickle.loads(blob)
    for a, b in zip(m._fitted, back._fitted, strict=True):
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert (back.n, back.fitted_on, back.n_fits, back.fit_seconds) == (
        m.n, m.fitted_on, m.n_fits, m.fit_seconds)  # fmt: skip
    np.testing.assert_array_equal(back.X, m.X)
    np.testing.assert_array_equal(back.Y, m.Y)
    assert back._X.shape == m._X.shape  # capacity given back: appending goes on as before
    q = np.random.default_rng(5).normal(size=(64, m.n_features))
    np.testing.assert_array_equal(back.predict_targets(q), m.predict_targets(q))
    m.fit()
    back.fit()
    for a, b in zip(m._fitted, back._fitted, strict=True):
        np.testing.assert_array_equal(a.value, b.value)
    # the trees and sorted inputs are what the rows-only pickle leaves out: several times smaller
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(DecomposedForwardModel, "_regrowable", lambda self: False)
        with_trees = pickle.dumps(m)
    assert len(blob) * 3 < len(with_trees)
    # and a pickle that holds its trees (as checkpoints written before this did) still loads
    old = pickle.loads(with_trees)
    np.testing.assert_array_equal(old.predict_targets(q), m.predict_targets(q))


@pytest.mark.parametrize(
    "config",
    [
        {"regressor": "extra_trees", "regressor_params": {"n_estimators": 3}},
        {"regressor": "forest", "regressor_params": {"n_estimators": 3}},
        {"tree_builder": "sklearn", "termination": "learned"},
    ],
    ids=["extra_trees", "forest", "sklearn_tree_learned_termination"],
)
def test_sklearn_tree_models_pickle_their_rows_and_grow_the_same_trees_again(config):
    """Ensembles (the Swimmer's 5 extra trees: ~100 MB of trees at 15k rows) and sklearn's own
    trees are left out of the pickle too, grown again on load from their fixed seeds."""
    m = _model(1500, **config)
    blob = pickle.dumps(m)
    back = pickle.loads(blob)
    assert [dec.trees.digest(f) for f in back._fitted] == [dec.trees.digest(f) for f in m._fitted]
    assert all(dec.trees.digest(f) is not None for f in m._fitted)
    q = np.random.default_rng(5).normal(size=(64, m.n_features))
    np.testing.assert_array_equal(back.predict_targets(q), m.predict_targets(q))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(DecomposedForwardModel, "_regrowable", lambda self: False)
        with_trees = pickle.dumps(m)
    assert len(blob) * 3 < len(with_trees)
    m.fit()
    back.fit()
    np.testing.assert_array_equal(back.predict_targets(q), m.predict_targets(q))


def test_a_model_of_another_regressor_keeps_it_in_the_pickle():
    m = _model(300, regressor="ridge")
    assert not m._regrowable()
    back = pickle.loads(pickle.dumps(m))
    q = np.random.default_rng(5).normal(size=(8, m.n_features))
    np.testing.assert_array_equal(back.predict_targets(q), m.predict_targets(q))


def _value(n: int, fits: int = 2):
    from fml.models.value import FittedValue, ValueConfig

    rng = np.random.default_rng(2)
    v = FittedValue(3, ValueConfig(iterations_per_fit=2), seed=7)  # 20 extra trees
    for _fit in range(fits):
        for _ in range(n):
            s = rng.normal(size=3)
            v.add(s, float(rng.normal()), s + 0.1 * rng.normal(size=3), bool(rng.random() < 0.05))
        v.fit()
    for _ in range(17):  # transitions since the last fit
        s = rng.normal(size=3)
        v.add(s, 0.5, s, False)
    return v


def test_a_value_pickles_its_transitions_and_targets_and_grows_the_same_trees_again():
    v = _value(700)
    assert v.n == 1417 and v._fit_rows == 1400 and v._r.size == 2048 and v.iterations == 4
    blob = pickle.dumps(v)
    back = pickle.loads(blob)
    assert dec.trees.digest(back.model) == dec.trees.digest(v.model)
    assert (back.n, back.iterations, back._fit_rows, back._r.size) == (1417, 4, 1400, 2048)
    q = np.random.default_rng(5).normal(size=(64, 3))
    np.testing.assert_array_equal(back.predict(q), v.predict(q))
    v.fit()
    back.fit()  # the iterations go on from the same value and targets
    np.testing.assert_array_equal(back.predict(q), v.predict(q))
    with_trees = pickle.dumps({k: x for k, x in v.__dict__.items()})
    assert len(blob) * 3 < len(with_trees)
    # a value of the version before (no targets kept) pickles and loads with its trees
    old = type(v).__new__(type(v))
    old.__dict__.update({k: x for k, x in v.__dict__.items() if k not in ("_fit_rows", "_target")})
    again = pickle.loads(pickle.dumps(old))
    assert again.model is not None and again._target is None
    np.testing.assert_array_equal(again.predict(q), v.predict(q))


def test_value_trees_that_do_not_grow_again_the_same_are_an_error(monkeypatch):
    from fml.models import value as value_module

    blob = pickle.dumps(_value(300, fits=1))
    monkeypatch.setattr(value_module.trees, "digest", lambda t: "x")
    with pytest.raises(RuntimeError, match="value's trees grown again"):
        pickle.loads(blob)


def test_an_ensemble_and_value_run_resumes_to_identical_episodes(tmp_path):
    """A run whose checkpoints leave its ensemble's and value's trees out, cut off and resumed,
    plays the uninterrupted run's episodes (Pendulum: the box preset's 3 extra trees)."""
    params = {"regressor": "extra_trees", "regressor_params": {"n_estimators": 3},
              "value": "fitted", "value_interval": 200, "horizon": 10, "population": 20}  # fmt: skip
    spec = prepare("dfm", "Pendulum-v1", 650, 4, params)
    folder = tmp_path / "ck"
    interrupted(spec, folder, 250, 520)
    _, _, payload = checkpoint.latest(folder)
    assert b"sklearn.tree._tree" not in payload  # no tree of the model's or the value's
    got = run(spec, checkpointing=Checkpointing(folder, every_steps=250)).episodes
    pd.testing.assert_frame_equal(got, run(spec).episodes)


def test_trees_that_do_not_grow_again_the_same_are_an_error(monkeypatch):
    blob = pickle.dumps(_model(500))
    real = dec.trees.digest
    monkeypatch.setattr(dec.trees, "digest", lambda t: real(t) + "x")
    with pytest.raises(RuntimeError, match="differ from the checkpointed ones"):
        pickle.loads(blob)


def test_carry_save_restore_resumes_to_identical_episodes(tmp_path):
    store = tmp_path / "store"
    spec = prepare("dfm", "LunarLander-v3", 700, 3)
    run_id = "LunarLander-v3__dfm__x__s3"
    folder = store / ".checkpoints" / run_id
    interrupted(spec, folder, 250, 520)
    assert [checkpoint.checkpoint_step(p) for p in checkpoint.checkpoints(folder)] == [250, 500]
    lines = carry.save(store)
    assert len(lines) == 1 and "step 500 carried" in lines[0]
    carried = list((store / carry.CARRY / run_id).iterdir())
    assert [p.name for p in carried] == ["checkpoint-0000000500.pkl.xz"]
    assert carry.save(store) == [f"{run_id}: step 500 already carried"]

    shutil.rmtree(store / ".checkpoints")  # another machine: only what git carried
    assert carry.restore(store) == [f"{run_id}: restored at step 500"]
    assert carry.restore(store) == [f"{run_id}: step 500 here already (carried 500)"]
    got = run(spec, checkpointing=Checkpointing(folder, every_steps=250)).episodes
    pd.testing.assert_frame_equal(got, run(spec).episodes)

    (store / f"{run_id}.parquet").write_bytes(b"")  # the run finished and was stored
    assert carry.save(store) == [f"{run_id}: finished, carried checkpoint dropped"]
    assert not (store / carry.CARRY / run_id).exists()
    assert carry.restore(store) == []


def test_a_checkpoint_over_the_size_limit_is_not_carried(tmp_path):
    """Large checkpoints (SAC's replay buffer, CEM's memory) stay local, said in one line."""
    store = tmp_path / "store"
    checkpoint.write(store / ".checkpoints" / "big", 10, {"run": "big"}, b"x" * 5000)
    checkpoint.write(store / ".checkpoints" / "small", 10, {"run": "small"}, b"x" * 50)
    lines = carry.save(store, max_bytes=2000)
    assert lines[0].startswith("big: step 10 not carried (") and "limit" in lines[0]
    assert lines[1] == "small: step 10 carried (0.0 MB)"
    assert not (store / carry.CARRY / "big").exists()
    assert [p.name for p in (store / carry.CARRY / "small").iterdir()] == [
        "checkpoint-0000000010.pkl.xz"
    ]


def test_a_torn_carried_checkpoint_is_refused(tmp_path, capsys):
    from fml.cli import main

    store = tmp_path / "store"
    folder = store / ".checkpoints" / "r"
    checkpoint.write(folder, 10, {"run": "r"}, b"payload" * 100)
    assert main(["carry", "save", str(store)]) == 0
    assert "r: step 10 carried" in capsys.readouterr().out
    path = next((store / carry.CARRY / "r").iterdir())
    import lzma

    data = lzma.decompress(path.read_bytes())
    path.write_bytes(lzma.compress(data[:-5]))
    shutil.rmtree(store / ".checkpoints")
    with pytest.raises(checkpoint.CheckpointError, match="torn"):
        carry.restore(store)
    assert not checkpoint.checkpoints(folder)


def test_an_agent_pickled_before_later_options_resumes():
    """A checkpoint of an earlier version (paper-v7) lacks the agent's and configs' later
    attributes (the value option, shaped worlds, later config fields): they take their off
    defaults, and the agent goes on (it failed at its first step before)."""
    from fml.agents import make_agent
    from fml.envs import make_env

    env = make_env("Pendulum-v1", seed=0)
    agent = make_agent("dfm", env, 0, {"population": 8, "horizon": 4})
    env.reset(seed=0)
    agent.learn(150)
    for name in ("value", "_since_value", "eval_world"):
        del agent.__dict__[name]
    for name in ("value", "pessimism", "max_disagreement"):
        object.__delattr__(agent.config, name)
    object.__delattr__(agent.config.model, "incremental_refit")
    old = pickle.loads(pickle.dumps(agent))
    assert old.value is None and old.eval_world is old.world and old._since_value == 0
    assert old.config.value == "none" and old.config.pessimism == 0.0
    assert old.config.model.incremental_refit is False
    old.env = env
    old.learn(120)  # observes, refits and plans as before
    assert old.model.n == 270
