"""`uavgames hinf` (mounted by the lead) tested on the Typer app object."""

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from uavgames.hinf.cli import app
from uavgames.hinf.plant_files import builtin_plants, load_plant
from uavgames.models import f16_lateral as f16m

from .conftest import random_plant

runner = CliRunner()

DESIGN_KEYS = {"method", "K", "N", "P", "F", "iterations", "converged", "history", "certificate"}
CERT_KEYS = {"stable", "stable_worst_case", "max_real_eig", "l2_gain", "gamma", "sufficient_condition", "cost"}


def _json(args):
    res = runner.invoke(app, args)
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stdout
    return res.exit_code, json.loads(lines[0])


@pytest.mark.parametrize("method", ["nash", "suboptimal", "alg1", "alg2", "alg3", "alg4"])
def test_design_f16_json(method):
    code, out = _json(["design", "f16-lateral", "--method", method, "--json"])
    assert code == 0
    assert DESIGN_KEYS <= set(out) and CERT_KEYS <= set(out["certificate"])
    assert out["method"] == method
    c = out["certificate"]
    assert c["stable"] and c["stable_worst_case"] and c["gamma"] == 2.5
    assert c["l2_gain"] < 2.5
    assert len(out["history"]) == out["iterations"] and out["converged"]
    assert {"k", "F", "K", "N", "cost"} <= set(out["history"][-1])
    if method != "alg4":
        assert np.array(out["K"]).shape == (2, 4)
        assert np.max(np.abs(np.array(out["K"]) - f16m.K_NASH_SEED)) < 5e-3
    else:
        assert np.array(out["K"]).shape == (2, 8)  # F~ on Y = [y; y']
        assert np.array(out["F"]).shape == (2, 6)


def test_gamma_star_json():
    code, out = _json(["gamma-star", "f16-lateral", "--json"])
    assert code == 0
    assert out["gamma_star"] == pytest.approx(0.0371374, abs=1e-6)
    assert out["gamma_star_kleinman"] == pytest.approx(0.0641657, abs=1e-6)
    res = runner.invoke(app, ["gamma-star", "f16-lateral"])
    assert res.exit_code == 0 and "0.0371" in res.stdout


def test_gamma_option_and_set_overrides():
    _, a = _json(["design", "f16-lateral", "--gamma", "5", "--json"])
    _, b = _json(["design", "f16-lateral", "--set", "gamma=5", "--json"])
    assert a["certificate"]["gamma"] == 5.0 and a["K"] == b["K"]
    _, c = _json(["design", "f16-lateral", "--method", "alg1", "--set", "algorithm.variant=newton", "--json"])
    assert c["extras"]["variant"] == "newton"


@pytest.mark.parametrize("args, error", [
    (["design", "f16-lateral", "--gamma", "0.03", "--json"], "RiccatiError"),
    (["design", "f16-lateral", "--method", "alg3", "--gamma", "0.03", "--json"], "RiccatiError"),
    (["design", "no-such-plant", "--json"], "ScenarioError"),
    (["design", "f16-lateral", "--method", "magic", "--json"], "ScenarioError"),
    (["design", "f16-lateral", "--set", "colour=red", "--json"], "ScenarioError"),
    (["design", "f16-lateral", "--set", "C=[[1,0,0,0,0,0],[2,0,0,0,0,0]]", "--json"], "RankDeficientError"),
    (["design", "f16-lateral", "--method", "alg1", "--set", "F0=[[0,0,0,0,-5,0],[0,0,0,0,0,-5]]", "--json"],
     "NotStabilizingError"),
    (["design", "f16-lateral", "--method", "alg3", "--set", "learning.n_groups=20", "--json"],
     "NotPersistentlyExcitingError"),
    (["design", "example-4state", "--method", "alg3", "--set", "F0=null", "--json"], "NotStabilizingError"),
    (["gamma-star", "no-such-plant", "--json"], "ScenarioError"),
])
def test_named_errors_exit_2_with_one_json_object(args, error):
    code, out = _json(args)
    assert code == 2
    assert out["error"] == error and out["message"]


def test_plain_text_error_goes_to_stderr():
    res = runner.invoke(app, ["design", "f16-lateral", "--gamma", "0.03"])
    assert res.exit_code == 2
    assert "RiccatiError" in res.output


def test_user_plant_file(tmp_path):
    pl = random_plant(4)
    data = {k: np.asarray(getattr(pl, k)).tolist() for k in ("A", "B", "C", "D", "Q", "R", "F0")}
    data["gamma"] = float(pl.gamma)
    data["name"] = "mine"
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(data))
    _, nash = _json(["design", str(path), "--json"])
    _, a3 = _json(["design", str(path), "--method", "alg3", "--json"])  # default learning settings
    assert np.max(np.abs(np.array(a3["K"]) - np.array(nash["K"]))) <= 1e-4
    # without F0 the model-based methods compute one, the model-free ones say what is missing
    del data["F0"]
    path.write_text(yaml.safe_dump(data))
    code, a1 = _json(["design", str(path), "--method", "alg1", "--json"])
    assert code == 0 and np.allclose(a1["K"], nash["K"], atol=1e-8)


def test_builtin_plants_load():
    assert {"f16-lateral", "example-4state"} <= set(builtin_plants())
    pl, learning, _ = load_plant("f16-lateral")
    assert learning.k == f16m.K_ALG4 and pl.gamma == 2.5
    assert learning.groups_for(6, 2, 2) == 90


def test_shipped_f16_plant_file_is_the_model_exactly():
    """hinf/plants/f16-lateral.yaml is a plant file like any other; its numbers are those of
    models/f16_lateral.py (the one cited place), entry by entry, bit for bit."""
    from uavgames.hinf.plant import f16_lateral

    pl, learning, _ = load_plant("f16-lateral")
    ref = f16_lateral()
    for name in ("A", "B", "C", "D", "Q", "R", "F0"):
        np.testing.assert_array_equal(getattr(pl, name), getattr(ref, name), err_msg=name)
    assert pl.gamma == ref.gamma == f16m.GAMMA and pl.name == "f16-lateral"
    assert learning.k == f16m.K_ALG4
    assert {"f16-lateral", "example-4state"} <= set(builtin_plants())
