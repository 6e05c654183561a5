"""Every ``--json`` output of every command, errors included, is RFC 8259 JSON.

Each command is run through the real top-level app and its stdout parsed with
``parse_constant`` raising, which rejects ``NaN``/``Infinity``/``-Infinity``
(what ``jq``, browsers and most JSON parsers do).
"""

import json

import pytest
from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core.jsonio import dumps, loads_strict, to_jsonable

runner = CliRunner()


def _strict(args, code=0):
    res = runner.invoke(app, args)
    lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, (args, res.stdout, res.exception)
    out = loads_strict(lines[0])
    assert res.exit_code == code, (args, res.stdout)
    return out


@pytest.mark.parametrize("args", [
    ["run", "single-circle", "--set", "sim.t_final=1"],
    ["run", "formation-directed-delay", "--set", "sim.t_final=1", "--set", "seed_form.t_final=5"],
    ["run", "pe-5-4-suboptimal", "--set", "sim.t_final=2"],  # not captured: capture_time_s is null
    ["analyze", "formation-directed"],  # beta_max_delay_independent is unbounded here
    ["formation", "analyze", "formation-directed-delay", "--model", "physical"],
    ["hinf", "design", "f16-lateral", "--method", "alg1"],
    ["hinf", "gamma-star", "f16-lateral"],
    ["reproduce", "--only", "error-matrix", "--only", "theorem3-delay"],
])
def test_command_json_is_strict(args, tmp_path):
    if args[0] == "run":
        args = [*args, "--out", str(tmp_path)]
    out = _strict([*args, "--json"])
    assert isinstance(out, dict) and "error" not in out


def test_unbounded_value_is_null_not_infinity():
    out = _strict(["analyze", "formation-directed", "--json"])
    assert out["beta_max_delay_independent"] is None  # documented: every beta is certified
    assert out["delay_margin_s"] is None and out["delay_independent"] is True


@pytest.mark.parametrize("args", [
    ["run", "no-such-scenario"],
    ["run", "single-circle", "--set", "sim.dt=.nan"],
    ["analyze", "single-circle"],
    ["formation", "analyze", "formation-directed", "--model", "bogus"],
    ["hinf", "design", "f16-lateral", "--method", "bogus"],
    ["hinf", "gamma-star", "no-such-plant"],
    ["reproduce", "--only", "nope"],
])
def test_errors_are_strict_json(args):
    out = _strict([*args, "--json"], code=2)
    assert set(out) == {"error", "message"} and out["message"]


def test_serialiser_converts_numpy_and_nonfinite():
    import numpy as np

    v = {"a": np.float64("inf"), "b": [np.nan, 1.5], "c": np.arange(3), "d": np.bool_(True), "e": 1 + 2j}
    assert to_jsonable(v) == {"a": None, "b": [None, 1.5], "c": [0, 1, 2], "d": True, "e": [1.0, 2.0]}
    assert json.loads(dumps(v))["a"] is None
    with pytest.raises(TypeError, match="cannot serialise"):
        to_jsonable(object())
    with pytest.raises(ValueError, match="non-standard"):
        loads_strict('{"x": Infinity}')
