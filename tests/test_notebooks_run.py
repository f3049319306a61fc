"""Every notebook runs end to end through papermill on its smoke parameters and makes its figures;
the notebook list and the parameter files agree; bad parameter keys are refused by name."""

import json
import subprocess
from pathlib import Path

import pytest

from fml.experiment.notebooks import (
    NOTEBOOKS,
    SCALES,
    load_params,
    notebook_parameters,
    run_notebook,
)
from fml.paths import NOTEBOOKS_DIR, PARAMS_DIR, PROJECT_ROOT, SCALE_FIGURES
from fml.settings import ConfigError

EXPECTED_FIGURES = {
    "00_quickstart": ["00_learning_curve.png", "00_decision.png", "00_tree.png"],
    "01_model_accuracy": ["01_state_error_vs_depth.png", "01_reward_error_vs_depth.png",
                          "01_fit_predict_time.png"],
    "02_planner_comparison": ["02_planners.png", "02_rhea_horizon.png"],
    "03_benchmark": ["03_learning_curves.png", "03_learning_curves.pdf", "table2.md", "sample_efficiency.png",
                     "table2.csv", "table2.tex", "table2_sensitivity.md", "table2_sensitivity.csv"],
    "04_beyond_the_paper": ["04_evaluation.png", "04_evaluation.csv", "04_training.csv",
                            "04_cost.csv", "04_preset.png", "04_preset.csv", "04_horizon.png",
                            "04_horizon.csv", "04_planners.png", "04_planners.csv",
                            "04_shortfall.csv", "04_choice.csv", "04_choice.png",
                            "04_goals_100k.csv", "04_shortfall_100k.csv"],
    "05_build_it_yourself": ["05_learning_curve.png", "05_episodes.csv", "05_comparison.csv"],
}  # fmt: skip


def test_notebook_list_and_params_files_agree():
    on_disk = sorted(p.stem for p in NOTEBOOKS_DIR.glob("*.ipynb"))
    assert on_disk == sorted(NOTEBOOKS)
    notebook_dirs = sorted(
        p.name for p in PARAMS_DIR.iterdir() if p.is_dir() and p.name[:2].isdigit()
    )
    assert notebook_dirs == sorted(NOTEBOOKS)  # every params folder belongs to a notebook
    for name in NOTEBOOKS:
        files = sorted(p.stem for p in (PARAMS_DIR / name).glob("*.yaml"))
        assert files == sorted(SCALES), name
        for scale in SCALES:
            load_params(name, scale)  # every key is a parameter of the notebook
        assert "figures_dir" in notebook_parameters(name)


def test_reproduce_checks_its_overrides_before_running_anything(capsys, monkeypatch):
    import fml.experiment.notebooks as nbmod
    from fml.cli import main

    def never(*args, **kwargs):
        raise AssertionError("a notebook ran")

    monkeypatch.setattr(nbmod, "run_notebook", never)
    args = ["reproduce", "--scale", "smoke", "--notebooks", "02_planner_comparison"]
    assert main([*args, "--set", "compte=true"]) == 2
    err = capsys.readouterr().err
    assert "compte" in err and "compute" in err
    with pytest.raises(ConfigError, match="00_quickstart overrides"):  # not a parameter of 00
        nbmod.reproduce("smoke", ["02_planner_comparison", "00_quickstart"], {"compute": True})


def test_the_paper_scale_leaves_the_teaching_notebooks_out_unless_named(monkeypatch):
    """``make reproduce SCALE=paper`` runs the notebooks of the paper's studies only (00 and 05
    would each train a run); naming a teaching notebook still runs it."""
    import fml.experiment.notebooks as nbmod

    ran: list[str] = []
    monkeypatch.setattr(nbmod, "run_notebook", lambda name, *a, **k: ran.append(name))
    nbmod.reproduce("paper")
    assert ran == ["01_model_accuracy", "02_planner_comparison", "03_benchmark",
                   "04_beyond_the_paper"]  # fmt: skip
    ran.clear()
    nbmod.reproduce("paper", ["00_quickstart"])
    nbmod.reproduce("default")
    assert ran == ["00_quickstart", *nbmod.NOTEBOOKS]


def test_unknown_parameter_is_an_error_naming_the_key(tmp_path, monkeypatch):
    import fml.experiment.notebooks as nbmod

    (tmp_path / "00_quickstart").mkdir()
    (tmp_path / "00_quickstart" / "smoke.yaml").write_text("task: CartPole-v1\nstesp: 10\n")
    monkeypatch.setattr(nbmod, "PARAMS_DIR", tmp_path)
    with pytest.raises(ConfigError) as err:
        load_params("00_quickstart", "smoke")
    assert "stesp" in str(err.value) and "steps" in str(err.value)
    with pytest.raises(ConfigError, match="scale"):
        load_params("00_quickstart", "huge")


def _check_values(name, figs, params):
    """A value each notebook computes, from the table it saves beside its figures."""
    import numpy as np
    import pandas as pd

    if name == "00_quickstart":
        ep = pd.read_csv(figs / "00_episodes.csv")
        assert ep["length"].sum() == params["steps"] and ep["step"].iloc[-1] == params["steps"]
    elif name == "01_model_accuracy":
        err = pd.read_csv(figs / "01_errors.csv")
        assert set(err["setup"]) == set(params["setups"])
        assert set(err["depth"]) == set(range(1, params["horizon"] + 1))
        first = err[(err["depth"] == 1) & (err["target"] == "state")]
        assert np.isfinite(first["normalised"]).all() and (first["normalised"] >= 0).all()
    elif name == "02_planner_comparison":
        res = pd.read_csv(figs / "02_planners.csv")
        assert set(res["world"]) == {"simulator", "learned"}
        assert np.isfinite(res["mean_return"]).all() and len(res) >= 2 * len(params["tasks"])
    elif name == "03_benchmark":
        table = pd.read_csv(figs / "table2.csv")
        cells = {(t, a) for t in params["tasks"] for a in params["agents"]}
        got = {(t, a) for t, a in zip(table["task"], table["agent"], strict=True)}
        assert got <= cells and len(got) >= 3
        ran = table[table["runs"] > 0]
        assert len(ran) == len(table) and ran["last10_mean"].notna().all()
        assert (ran["runs"] == len(params["seeds"])).all()
    elif name == "04_beyond_the_paper":  # every variant evaluated at every point, once per seed
        ev = pd.read_csv(figs / "04_evaluation.csv")
        want = {(t, v, n) for t in params["tasks"] for v in params["variants"]
                for n in params["evaluate_at"]}  # fmt: skip
        assert set(zip(ev["task"], ev["agent"], ev["steps"], strict=True)) == want
        assert (ev["runs"] == len(params["seeds"])).all() and np.isfinite(ev["mean"]).all()
        cost = pd.read_csv(figs / "04_cost.csv")
        assert (cost["ms_per_decision"] > 0).all() and len(cost) == len(want) // len(
            params["evaluate_at"])  # fmt: skip
        goal = pd.read_csv(figs / "04_preset.csv")  # the preset beside the faithful agent
        assert set(zip(goal["task"], goal["steps"], strict=True)) == {
            (t, n) for t in params["tasks"] for n in params["evaluate_at"]}  # fmt: skip
        assert (goal["runs"] == len(params["preset_seeds"])).all()
        assert np.isfinite(goal["diff"]).all() and (goal["candidate"] == "dfm_plus").all()
        hz = pd.read_csv(figs / "04_horizon.csv")  # every horizon with and without the value
        assert set(zip(hz["horizon"], hz["value"], hz["steps"], strict=True)) == {
            (h, v, n) for h in params["horizons"] for v in (False, True)
            for n in params["evaluate_at"]}  # fmt: skip
        assert (hz["runs"] == len(params["seeds"])).all() and np.isfinite(hz["mean"]).all()
        pl = pd.read_csv(figs / "04_planners.csv")  # every planner on every model (box task)
        assert set(zip(pl["task"], pl["planner"], pl["model"], pl["steps"], strict=True)) == {
            (t, p, m, n) for t in params["planner_tasks"] for p in params["planners"]
            for m in params["planner_models"] for n in params["evaluate_at"]}  # fmt: skip
        assert (pl["runs"] == len(params["seeds"])).all() and (pl["ms_per_decision"] > 0).all()
        sf = pd.read_csv(figs / "04_shortfall.csv")  # the swaps on every task asked
        assert set(sf["task"]) == set(params["shortfall_tasks"]) and np.isfinite(sf["mean"]).all()
        assert {"as trained", "true simulator", "planner x4"} <= set(sf["condition"])
        assert (sf.loc[sf["condition"] == "as trained", "gain"] == 0).all()
    elif name == "05_build_it_yourself":  # from scratch = fml, bit for bit
        both = pd.read_csv(figs / "05_comparison.csv")
        assert both["identical"].all() and len(both) >= 3
        assert (both["return_ours"] == both["return_fml"]).all()
        assert both["length_ours"].sum() == params["steps"]
    meta = json.loads((figs / ("table2.json" if name == "03_benchmark" else
                               {"00_quickstart": "00_episodes.json", "01_model_accuracy":
                                "01_errors.json", "02_planner_comparison": "02_planners.json",
                                "04_beyond_the_paper": "04_evaluation.json",
                                "05_build_it_yourself": "05_episodes.json"}[name])
                       ).read_text())  # fmt: skip
    assert "scale smoke" in meta["stamp"]


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_on_smoke_parameters(name, tmp_path):
    figs = tmp_path / "figures"
    overrides = {"figures_dir": str(figs)}
    if "store" in notebook_parameters(name):
        overrides["store"] = str(tmp_path / "store")
    out = run_notebook(name, "smoke", overrides=overrides, out_dir=tmp_path,
                       report_dir=tmp_path / "reports")  # fmt: skip
    assert Path(out).exists()
    html = (tmp_path / "reports" / f"{name}.html").read_text()  # readable without running
    assert "data:image/png;base64" in html and "Traceback" not in html
    for fig in EXPECTED_FIGURES[name]:
        assert (figs / fig).exists(), fig
    _check_values(name, figs, load_params(name, "smoke"))


def _tracked_state() -> str:
    return subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                          cwd=PROJECT_ROOT, capture_output=True, text=True, check=True).stdout  # fmt: skip


@pytest.mark.slow
def test_a_smoke_run_changes_no_tracked_file(tmp_path):
    """Figures know their scale: a smoke run at its own folders leaves figures/ alone."""
    before = _tracked_state()
    run_notebook("00_quickstart", "smoke", out_dir=tmp_path)
    assert _tracked_state() == before
    assert (SCALE_FIGURES["smoke"] / "00_learning_curve.png").exists()


@pytest.mark.slow
def test_paper_scale_benchmark_regenerates_from_a_stored_fixture_without_computing(tmp_path):
    import hashlib

    import pandas as pd
    import yaml

    fixture = PROJECT_ROOT / "tests" / "fixtures"
    store = fixture / "store"

    def digest():
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in store.glob("*")}

    before = digest()
    figs = tmp_path / "figures"
    # as the paper's own parameters: a second file (seeds 5-9) of which nothing is stored yet
    more = tmp_path / "paper-fixture-more.yaml"
    spec = yaml.safe_load((fixture / "paper-fixture.yaml").read_text())
    more.write_text(yaml.safe_dump({**spec, "name": "paper-fixture-more", "seeds": [5],
                                    "store": str(store)}))  # fmt: skip
    run_notebook("03_benchmark", "paper", out_dir=tmp_path, overrides={
        "sweep_files": [str(fixture / "paper-fixture.yaml"), str(more)],
        "figures_dir": str(figs)})  # fmt: skip
    assert digest() == before  # nothing computed, nothing written to the store
    table = pd.read_csv(figs / "table2.csv")
    assert set(table["agent"]) == {"random", "dfm"} and (table["runs"] == 2).all()
    # the comparison with the original's runs is computed (a sweep with nothing stored once
    # turned every column into objects, and Welch's test failed on them)
    dfm = table.set_index("agent").loc["dfm"]
    assert dfm["orig_runs"] > 2 and 0 <= dfm["welch_p"] <= 1
    # the same comparison on the last 10, 20 and 50 episodes, DFM only (random has no original)
    windows = pd.read_csv(figs / "table2_sensitivity.csv")
    assert set(windows["agent"]) == {"dfm"} and sorted(windows["n"]) == [10, 20, 50]
    assert windows.set_index("n").loc[10, "diff"] == pytest.approx(dfm["diff"])
    assert (figs / "03_learning_curves.png").exists()
    stamp = json.loads((figs / "table2.json").read_text())["stamp"]
    # Table II says which commits made its runs
    assert "scale paper" in stamp and "commits" in stamp


def test_beyond_the_paper_at_paper_scale_labels_every_run_of_its_sweep():
    """04's paper scale reads the tuning sweep: every run of it is one of the notebook's
    variants (else the notebook would stop), and nothing is computed."""
    from fml.experiment.studies import ablation_runs

    p = load_params("04_beyond_the_paper", "paper")
    _, _, _, summary = ablation_runs(p["variants"], [], [], 0, [], sweep_file=p["sweep_file"],
                                     compute=False)  # fmt: skip
    # 10k: 2 tasks x 7 variants x 3 seeds; 20k: 5 tasks x (7 variants + the preset) x 3 seeds
    assert "42 runs" in summary and "120 runs" in summary and "core-hours" in summary
    from fml.experiment.studies import preset_runs

    _, _, _, summary = preset_runs(p["preset_variants"], [], [], 0, [],
                                   tuning_sweep_file=p["sweep_file"],
                                   sweep_file=p["preset_sweep_file"], compute=False)  # fmt: skip
    assert "20 runs" in summary  # 2 tasks x (dfm_plus, faithful) x report seeds 0-4
    # the 100k goal runs: every run of their sweep is the notebook's variant, read only
    from fml.experiment.studies import long_goal_runs

    ev, _, summary = long_goal_runs(p["long_goal_variants"], p["long_goal_sweep_file"])
    assert "15 runs" in summary and set(ev["agent"]) <= {"dfm_plus"}
    from fml.experiment.studies import planner_variants

    variants = planner_variants(p["planners"], p["planner_models"], base=p["planner_base"])
    _, _, _, summary = ablation_runs(variants, [], [], 0, [], sweep_file=p["planner_sweep_file"],
                                     compute=False)  # fmt: skip
    # CartPole: RHEA and iCEM, the Pendulum: and MPPI; on 2 models; tuning seeds 100-102
    assert "30 runs" in summary
    # the re-choice of the preset's halves reads the ablation and the probes' candidates
    from fml.experiment.studies import preset_rechoice

    _, ev, _, _ = ablation_runs(p["variants"], [], [], 0, [], sweep_file=p["sweep_file"],
                                compute=False)  # fmt: skip
    choice, summary = preset_rechoice(
        ev,
        p["choice_halves"],
        steps=p["choice_steps"],
        extra_variants=p["choice_variants"],
        extra_sweep_file=p["choice_sweep_file"],
        compute=False,
        cost_as=p["choice_cost_as"],
    )
    assert all(f"beyond-{probe}" in summary for probe in ("discrete-probe", "box-discount",
                                                           "box-value", "termination-probe"))  # fmt: skip
    assert set(choice["half"]) == {"discrete", "box"}
    # every candidate priced: each label is a measured kind or mapped to one
    assert choice["cost"].notna().all()
    assert "ensemble + value" in set(choice.loc[choice["half"] == "discrete", "candidate"])
    # a half the rule has chosen is the preset the code has (else change DFM_PLUS, and tag)
    from fml.experiment.studies import preset_status

    status = preset_status(choice, {**p["variants"], **p["choice_variants"]})
    assert len(status) == 2 and not [line for line in status if "NOT the preset" in line], status
