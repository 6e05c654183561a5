"""Bad input to kind ``containment`` (``mlf-quadrotor``): every case ends in a named error before any
compute, exit code 2, one strict-JSON object ``{"error": Name, "message": ...}`` on stdout with
``--json``, no traceback, nothing written to ``--out``, and a message that says what is wrong and what
to change.  Every case goes through the real top-level app (typer's CliRunner), both ``run`` and
``analyze``; the one valid case runs the LTI model for 2 s."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavgames import cli
from uavgames.core.registry import load_scenario
from uavgames.core.runner import LOCK_NAME
from uavgames.errors import DesignConditionError

runner = CliRunner()

SCENARIO = "mlf-quadrotor"
#: what a run fast enough for a test needs (the scenario's own: 60 s of the nonlinear quadrotor)
FAST = ["sim.t_final=2", "sim.dynamics=lti"]
#: Q with tiny velocity weights: Theorem 10's Qtilde_i = Q_i - gamma^-2 P_i D D' P_i is not PSD
SMALL_Q = "gains.Q=[0.1, 0.1, 0.1, 0.001, 0.001, 0.001]"
FOUR_LEADERS = ["leaders.positions=[[0, 0, 1], [3, 0, 1], [0, 3, 1], [1, 1, 3]]",
                "graph.leader_pinning=[[1, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]"]


def _reject_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def _strict(text: str) -> dict:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert len(lines) == 1, text
    out = json.loads(lines[0], parse_constant=_reject_constant)
    assert isinstance(out, dict), out
    return out


def _args(verb: str, overrides: list[str], out_dir) -> list[str]:
    args = [verb, SCENARIO]
    for o in overrides:
        args += ["--set", o]
    if verb == "run":
        args += ["--out", str(out_dir)]
    return [*args, "--json"]


def _fails(verb, overrides, tmp_path, error="ScenarioError", *, written=()):
    """Run ``verb`` with ``overrides``; assert a named error, exit 2, strict JSON, no traceback and
    that ``--out`` holds nothing but ``written``; return the message.  ``error=None``: any named error
    but ``InternalError``."""
    out_dir = tmp_path / "out"
    res = runner.invoke(cli.app, _args(verb, overrides, out_dir))
    assert res.exit_code == 2, (overrides, res.exit_code, res.stdout, res.stderr, res.exception)
    assert "Traceback" not in res.stdout + res.stderr
    out = _strict(res.stdout)
    assert set(out) == {"error", "message"}, out
    assert (out["error"] == error) if error is not None else (out["error"] != "InternalError"), out
    msg = out["message"]
    assert msg and "\n" not in msg
    assert "this is a bug" not in msg
    if out_dir.exists():
        assert sorted(p.name for p in out_dir.iterdir()) == sorted(written), list(out_dir.iterdir())
    return msg


def _has(msg: str, *parts: str) -> None:
    for p in parts:
        assert p in msg, (p, msg)


VERBS = pytest.mark.parametrize("verb", ["run", "analyze"])


# ----------------------------------------------------------------- Assumption 9 (seed 5.1.2)

@VERBS
def test_cyclic_follower_graph_names_the_cycle(verb, tmp_path):
    msg = _fails(verb, ["graph.follower_adjacency=[[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]"],
                 tmp_path)
    _has(msg, "Assumption 9", "cycle", "acyclic", "graph.follower_adjacency", "remove")
    m = re.search(r"cycle through followers ([\d, ]+)", msg)
    assert m, msg
    assert sorted(int(x) for x in m.group(1).split(",")) == [1, 2, 3, 4], msg


@VERBS
def test_follower_pinned_to_some_leaders_is_named(verb, tmp_path):
    msg = _fails(verb, ["graph.leader_pinning=[[1, 1, 1], [1, 0, 0], [0, 0, 0], [0, 0, 0]]"], tmp_path)
    _has(msg, "Assumption 9", "follower(s) 2 listen to some leaders but not all", "graph.leader_pinning",
         "every leader", "or to none")


@VERBS
def test_uninformed_follower_without_a_path_from_a_well_informed_one(verb, tmp_path):
    # follower 4 listens to nobody and to no leader
    msg = _fails(verb, ["graph.follower_adjacency=[[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]]"],
                 tmp_path)
    _has(msg, "Assumption 9", "uninformed follower(s) 4", "no directed path", "add an edge",
         "graph.follower_adjacency")
    assert "cycle" not in msg and "some leaders but not all" not in msg


@VERBS
def test_well_informed_follower_listening_to_an_uninformed_one(verb, tmp_path):
    # followers 1 and 2 well-informed; 1 -> 3 -> 4 and 3 -> 2: acyclic, every uninformed one reached,
    # but the well-informed follower 2 listens to the uninformed follower 3
    msg = _fails(verb, ["graph.leader_pinning=[[1, 1, 1], [1, 1, 1], [0, 0, 0], [0, 0, 0]]",
                        "graph.follower_adjacency=[[0, 0, 0, 0], [0, 0, 1, 0], [1, 0, 0, 0], [0, 0, 1, 0]]"],
                 tmp_path)
    _has(msg, "Assumption 9", "well-informed follower(s) listen to uninformed ones (2 <- 3)",
         "set those entries of graph.follower_adjacency to 0")
    assert "cycle" not in msg and "no directed path" not in msg


@VERBS
def test_no_well_informed_follower(verb, tmp_path):
    msg = _fails(verb, ["graph.leader_pinning=[[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]"], tmp_path)
    _has(msg, "no follower is well-informed", "graph.leader_pinning")


# ----------------------------------------------------------------- plant

@VERBS
def test_output_matrix_without_full_row_rank(verb, tmp_path):
    C = "[[1, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0], " \
        "[0, 0, 0, 0, 1, 0]]"
    msg = _fails(verb, [f"plant.C={C}"], tmp_path)
    _has(msg, "plant.C", "rank 5", "full row-rank", "remove the redundant rows")


@VERBS
def test_output_matrix_of_the_wrong_width(verb, tmp_path):
    msg = _fails(verb, ["plant.C=[[1, 0, 0, 0, 0, 0, 0]]"], tmp_path)
    _has(msg, "plant.C must be q x 6", "(1, 7)")


# ----------------------------------------------------------------- Theorem 10

def test_small_q_breaks_theorem10_in_the_python_api():
    scn = load_scenario(SCENARIO, [SMALL_Q])  # the schema accepts it: the condition needs the GAREs
    with pytest.raises(DesignConditionError, match="Qtilde"):
        scn.design_domain()
    assert load_scenario(SCENARIO).design_domain().theorem10_psd  # the seed's Q (5.57) passes


@VERBS
def test_small_q_is_a_design_condition_error(verb, tmp_path):
    # run: the runner has created and locked --out before the kind runs; nothing else is written
    msg = _fails(verb, [SMALL_Q, *FAST], tmp_path, "DesignConditionError",
                 written=(LOCK_NAME,) if verb == "run" else ())
    _has(msg, "Theorem 10", "Qtilde", "positive semidefinite", "follower(s) 1, 2, 3, 4", "gains.Q", "gamma")


def test_the_design_error_advice_clears_it_and_scaling_q_does_not():
    """The message advises lower R or higher gamma; scaling Q up (which it warns against) makes the
    smallest eigenvalue of Qtilde_i more negative."""
    with pytest.raises(DesignConditionError, match="lower gains.R or raise gains.gamma") as err:
        load_scenario(SCENARIO, [SMALL_Q]).design_domain()
    assert "does not help" in str(err.value)
    load_scenario(SCENARIO, [SMALL_Q, "gains.R=[0.1, 0.1, 0.1, 0.1]"]).design_domain()
    with pytest.raises(DesignConditionError):
        load_scenario(SCENARIO, ["gains.Q=[1, 1, 1, 0.01, 0.01, 0.01]"]).design_domain()  # 10 x SMALL_Q


# ----------------------------------------------------------------- shapes against the graph

@VERBS
def test_leader_positions_not_three_columns(verb, tmp_path):
    msg = _fails(verb, ["leaders.positions=[[0, 0], [1, 1], [2, 2]]"], tmp_path)
    _has(msg, "leaders.positions must be M x 3 = 3 x 3", "graph.leader_pinning", "(3, 2)")


@VERBS
def test_more_leader_positions_than_pinning_columns(verb, tmp_path):
    msg = _fails(verb, [FOUR_LEADERS[0]], tmp_path)
    _has(msg, "leaders.positions must be M x 3 = 3 x 3", "one row per column of graph.leader_pinning", "(4, 3)")


@VERBS
def test_follower_positions_of_the_wrong_shape(verb, tmp_path):
    msg = _fails(verb, ["followers.initial_positions=[[0, 0, 1], [3, 0, 1], [0, 3, 1]]"], tmp_path)
    _has(msg, "followers.initial_positions must be N x 3 = 4 x 3", "graph.follower_adjacency", "(3, 3)")
    msg = _fails(verb, ["followers.initial_positions=[[0, 0], [3, 0], [0, 3], [1, 1]]"], tmp_path)
    _has(msg, "followers.initial_positions must be N x 3 = 4 x 3", "(4, 2)")


@VERBS
def test_coupling_gains_of_the_wrong_length(verb, tmp_path):
    msg = _fails(verb, ["gains.c=[1, 1, 1]"], tmp_path)
    _has(msg, "gains.c needs one coupling gain per follower (4); got 3", "null")


@VERBS
def test_pinning_rows_not_one_per_follower(verb, tmp_path):
    msg = _fails(verb, ["graph.leader_pinning=[[1, 1, 1], [0, 0, 0], [0, 0, 0]]"], tmp_path)
    _has(msg, "graph.leader_pinning must be N x M", "N = 4 followers", "(3, 3)")


@VERBS
def test_weights_of_the_wrong_shape(verb, tmp_path):
    msg = _fails(verb, ["gains.Q=[1, 2, 3]"], tmp_path)
    _has(msg, "gains.Q must be a 6 x 6 matrix or its diagonal (6 numbers)", "(3,)")


# ----------------------------------------------------------------- values

@VERBS
@pytest.mark.parametrize("override, parts", [
    ("graph.follower_adjacency=[[0, 0, 0, 0], [-1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 1, 0]]",
     ("graph.follower_adjacency[1][0] = -1 < 0", "must be >= 0")),
    ("graph.leader_pinning=[[1, -1, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]]",
     ("graph.leader_pinning[0][1] = -1 < 0", "must be >= 0")),
    ("gains.c=[0.333, -1.5, 3.0, 3.0]", ("field 'gains.c.1'", "greater than 0")),
    ("gains.gamma=-3", ("field 'gains.gamma'", "greater than 0")),
])
def test_negative_weight(verb, override, parts, tmp_path):
    _has(_fails(verb, [override], tmp_path), *parts)


@VERBS
def test_self_loop(verb, tmp_path):
    msg = _fails(verb, ["graph.follower_adjacency=[[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 2, 0], [1, 0, 1, 0]]"],
                 tmp_path)
    _has(msg, "self loop at follower 3", "a_ii = 2", "set the diagonal to 0")


@VERBS
@pytest.mark.parametrize("override, field", [
    ("graph.follower_adjacency=[[0, 0, 0, 0], [.nan, 0, 0, 0], [0, 1, 0, 0], [1, 0, 1, 0]]",
     "graph.follower_adjacency.1.0"),
    ("graph.leader_pinning=[[1, 1, .inf], [0, 0, 0], [0, 0, 0], [0, 0, 0]]", "graph.leader_pinning.0.2"),
    ("leaders.positions=[[0, 0, .nan], [2, 0, 1.5], [1, 2, 2]]", "leaders.positions.0.2"),
    ("followers.initial_positions=[[-1, -1, 0.5], [.nan, -1, 1], [3, 3, 1.5], [-1, 3, 2]]",
     "followers.initial_positions.1.0"),
    ("gains.gamma=.nan", "gains.gamma"),
    ("gains.c=[0.333, 1.5, .nan, 3.0]", "gains.c.2"),
    ("gains.Q=[0.1, 0.1, 0.1, 5, 5, .nan]", "gains.Q"),
    ("plant.mass=.nan", "plant.mass"),
    ("sim.dt=.nan", "sim.dt"),
    ("sim.tilt_limit=.inf", "sim.tilt_limit"),
])
def test_nan_and_inf_from_yaml(verb, override, field, tmp_path):
    msg = _fails(verb, [override], tmp_path)
    _has(msg, f"field '{field}", "finite")


@VERBS
def test_dt_not_dividing_control_dt(verb, tmp_path):
    msg = _fails(verb, ["sim.dt=0.003", *FAST], tmp_path)
    _has(msg, "sim.control_dt = 0.002 s is not a whole multiple of sim.dt = 0.003 s",
         "choose sim.control_dt = n * sim.dt")


@VERBS
@pytest.mark.parametrize("tilt", ["1.5707963267948966", "1.6", "3"])
def test_tilt_limit_at_or_beyond_a_right_angle(verb, tilt, tmp_path):
    msg = _fails(verb, [f"sim.tilt_limit={tilt}", *FAST], tmp_path)
    _has(msg, "sim.tilt_limit", "must be below pi/2", "pi/6")


@VERBS
def test_unknown_field_and_bad_dynamics(verb, tmp_path):
    _has(_fails(verb, ["graph.pinning=[[1, 1, 1]]"], tmp_path), "field 'graph.pinning'", "unknown field")
    _has(_fails(verb, ["sim.dynamics=linear"], tmp_path), "field 'sim.dynamics'", "'nonlinear' or 'lti'")


# ----------------------------------------------------------------- analyze's options

def test_analyze_model_flag_is_for_formations_only(tmp_path):
    for model in ("seed", "physical"):
        res = runner.invoke(cli.app, ["analyze", SCENARIO, "--model", model, "--json"])
        assert res.exit_code == 2, (res.stdout, res.exception)
        assert "Traceback" not in res.stdout + res.stderr
        out = _strict(res.stdout)
        assert out["error"] == "ScenarioError", out
        _has(out["message"], "--model does not apply to a containment scenario", "remove it")


def test_analyze_a_kind_without_analysis():
    res = runner.invoke(cli.app, ["analyze", "single-circle", "--json"])
    assert res.exit_code == 2, (res.stdout, res.exception)
    assert "Traceback" not in res.stdout + res.stderr
    out = _strict(res.stdout)
    assert out["error"] == "ScenarioError", out
    _has(out["message"], "'single-circle'", "no analysis", "containment", "formation")


def test_error_without_json_is_one_line_on_stderr(tmp_path):
    res = runner.invoke(cli.app, ["run", SCENARIO, "--set", "gains.c=[1, 1, 1]", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and res.stdout == ""
    err = res.stderr.strip()
    assert err.startswith("error: ScenarioError: ") and "\n" not in err and "Traceback" not in err
    assert "gains.c needs one coupling gain per follower" in err
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------- numerical extremes (found here)

@VERBS
def test_huge_gamma_is_a_named_error(verb, tmp_path):
    _fails(verb, ["gains.gamma=1e300", *FAST], tmp_path, None, written=(LOCK_NAME,) if verb == "run" else ())


def test_large_gamma_does_not_advise_a_larger_gamma(tmp_path):
    res = runner.invoke(cli.app, ["analyze", SCENARIO, "--set", "gains.gamma=1e8", "--json"])
    out = _strict(res.stdout)
    assert res.exit_code == 0 or "increase gamma" not in out["message"], out


# ----------------------------------------------------------------- valid overrides work

def test_four_leaders_run_and_analyze(tmp_path):
    out_dir = tmp_path / "out"
    res = runner.invoke(cli.app, _args("run", [*FOUR_LEADERS, *FAST], out_dir))
    assert res.exit_code == 0, (res.stdout, res.stderr, res.exception)
    out = _strict(res.stdout)
    assert out["scenario"] == SCENARIO and out["exit_reason"] == "finished", out
    assert out["metrics"]["t_end_s"] == pytest.approx(2.0)
    assert len(out["metrics"]["final_positions_m"]) == 4
    assert out["outputs"] and all(Path(p).exists() for p in out["outputs"]), out["outputs"]
    assert (out_dir / f"{SCENARIO}-summary.json").exists()

    res = runner.invoke(cli.app, _args("analyze", FOUR_LEADERS, out_dir))
    assert res.exit_code == 0, (res.stdout, res.exception)
    out = _strict(res.stdout)
    assert out["assumption9"] is True and out["theorem10_psd"] is True, out
    assert out["well_informed"] == [1] and out["uninformed"] == [2, 3, 4]
    assert len(out["containment_target_m"]) == 4


def test_lower_r_or_higher_gamma_clears_the_design_error():
    """The other two remedies the DesignConditionError names do work."""
    assert load_scenario(SCENARIO, [SMALL_Q, "gains.R=[0.1, 0.1, 0.1, 0.1]"]).design_domain().theorem10_psd
    assert load_scenario(SCENARIO, [SMALL_Q, "gains.gamma=100"]).design_domain().theorem10_psd
