"""Every notebook runs end to end through papermill on its smoke parameters and makes its figures;
the notebook list and the parameter files agree; bad parameter keys are refused by name."""

from pathlib import Path

import pytest

from fml.experiment.notebooks import (
    NOTEBOOKS,
    SCALES,
    load_params,
    notebook_parameters,
    run_notebook,
)
from fml.paths import NOTEBOOKS_DIR, PARAMS_DIR
from fml.settings import ConfigError

EXPECTED_FIGURES = {
    "00_quickstart": ["00_learning_curve.png", "00_decision.png", "00_tree.png"],
    "01_model_accuracy": ["01_state_error_vs_depth.png", "01_reward_error_vs_depth.png",
                          "01_fit_predict_time.png"],
    "02_planner_comparison": ["02_planners.png", "02_rhea_horizon.png"],
    "03_benchmark": ["03_learning_curves.png", "03_learning_curves.pdf", "table2.md",
                     "table2.csv", "table2.tex"],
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


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_on_smoke_parameters(name, tmp_path):
    figs = tmp_path / "figures"
    overrides = {"figures_dir": str(figs)}
    if "store" in notebook_parameters(name):
        overrides["store"] = str(tmp_path / "store")
    out = run_notebook(name, "smoke", overrides=overrides, out_dir=tmp_path)
    assert Path(out).exists()
    for fig in EXPECTED_FIGURES[name]:
        assert (figs / fig).exists(), fig
