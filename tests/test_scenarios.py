"""Seed scenarios single-circle / single-figure8 (Figs 9-10) and scenario validation.

Tolerances are ours, stated here, from what the dynamics must do -- the seed
prints no numbers for these figures, only "the tracking error is maintained
inside the acceptable bounds" and "after finishing the complete ... trajectory,
the error goes to zero" (section 2.5.1).
"""

import math

import numpy as np
import pytest

from uavgames.core.registry import builtin_names, load_scenario, run, validate
from uavgames.errors import ScenarioError


@pytest.fixture(scope="module", params=["single-circle", "single-figure8"])
def seed_run(request):
    scn = load_scenario(request.param)
    r = run(scn)
    return request.param, r, r.built


def test_builtins_listed():
    assert {"single-circle", "single-figure8"} <= set(builtin_names())


def test_seed_tracking_bounded_and_shrinking(seed_run):
    name, r, built = seed_run
    res, m = r.sim, r.metrics
    assert res.exit_reason.value == "finished"
    # bounded: below a third of the 1 m radius at all times
    assert m["max_position_error_m"] < 0.35
    # shrinking after the path ends (t = 15 + 4 pi s) and small at the end
    assert m["final_position_error_m"] < 0.2 * m["position_error_at_trajectory_end_m"]
    assert m["final_position_error_m"] < 5e-3
    err = np.linalg.norm(res.position_error[:, 0], axis=-1)
    after = res.t >= built.trajectory.t_end + 5.0
    assert np.all(np.diff(err[after][::250]) < 0)  # monotone decay, sampled every 0.5 s
    # hover thrust at the end equals m g (2.17) -- to 1e-6 relative
    assert m["hover_thrust_N"] == pytest.approx(built.params.mass * built.params.g, rel=1e-6)
    assert m["max_tilt_deg"] < 30


def test_figure8_is_harder_than_circle():
    circle = run(load_scenario("single-circle", ["sim.t_final=27"]))
    eight = run(load_scenario("single-figure8", ["sim.t_final=27"]))
    assert eight.metrics["rms_position_error_m"] > circle.metrics["rms_position_error_m"]


def test_override_and_yaml_values():
    scn = load_scenario("single-circle", ["trajectory.omega=0.7", "gains.K1=[1, 1, 1]", "sim.t_final=12"])
    assert scn.trajectory.omega == 0.7 and scn.gains.K1 == (1.0, 1.0, 1.0) and scn.sim.t_final == 12


@pytest.mark.parametrize(
    "override, field",
    [
        ("trajectory.omega=.nan", "trajectory.omega"),
        ("sim.dt=-1", "sim.dt"),
        ("gains.K1=[1, 2]", "gains.K1"),
        ("vehicle.mas=1", "vehicle.mas"),
        ("trajectory.kind=spiral", "trajectory.kind"),
        ("vehicle.mass=.inf", "vehicle.mass"),
    ],
)
def test_invalid_override_names_field(override, field):
    with pytest.raises(ScenarioError, match=f"field '{field}"):
        load_scenario("single-circle", [override])


def test_missing_field_and_nan_in_file(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("description: no name here\n")
    with pytest.raises(ScenarioError, match="field 'name': this field is required"):
        load_scenario(p)
    p.write_text("name: x\nvehicle:\n  inertia: [1.0e-3, .nan, 1.0e-3]\n")
    with pytest.raises(ScenarioError, match=r"field 'vehicle.inertia.1': must be a finite number"):
        load_scenario(p)


def test_unknown_scenario_and_malformed_override():
    with pytest.raises(ScenarioError, match="neither a file nor a built-in"):
        load_scenario("no-such-scenario")
    with pytest.raises(ScenarioError, match="no '='"):
        load_scenario("single-circle", ["sim.t_final"])
    with pytest.raises(ScenarioError, match="not a mapping"):
        load_scenario("single-circle", ["name.x=1"])


def test_rate_mismatch_in_scenario_raises_rate_error():
    from uavgames.errors import RateError

    scn = validate({"name": "x", "sim": {"dt": 0.003, "control_dt": 0.002}})
    with pytest.raises(RateError, match="whole multiple"):
        run(scn)
    assert math.isclose(scn.sim.dt, 0.003)


def test_formation_schema_errors():
    with pytest.raises(ScenarioError, match="square"):
        load_scenario("formation-directed", ["links.delay.kind=per-link", "links.delay.per_link=[[0, 1], [1]]"])
    with pytest.raises(ScenarioError, match="pinning needs 3"):
        load_scenario("formation-directed", ["graph.pinning=[1, 0]"])
    with pytest.raises(ScenarioError, match="offsets must be 3 triples"):
        load_scenario("formation-directed", ["offsets=[1, 2]"])
    with pytest.raises(ScenarioError, match="links.loss.p"):
        load_scenario("formation-directed", ["links.loss.kind=bernoulli", "links.loss.p=1.5"])
    with pytest.raises(ScenarioError, match="links.delay.tau"):
        load_scenario("formation-directed", ["links.delay.tau=-1"])


def test_tiny_seed_form_delay_is_refused():
    from uavgames.delay import simulate_dde
    from uavgames.errors import DelayError

    with pytest.raises(DelayError, match="exceed"):
        simulate_dde([[-1.0]], [[0.5]], 1e-7, [1.0], 60.0)
