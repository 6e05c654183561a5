"""The PettingZoo environment ``uavgames.pursuit.env.PursuitEvasionEnv`` (extra ``uavgames[rl]``).

PettingZoo's own parallel API test; the exact Nash policies played in the env give ``uavgames run
pe-5-4``'s capture time to the last bit (closed-loop steps are steps of ``simulate_kinematic``);
zero-sum rewards whose Nash return is the drop in the exact value; seeded resets, clipping, capture,
truncation and bad input as named errors; ``import uavgames.pursuit`` loads no PettingZoo.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core.jsonio import loads_strict
from uavgames.errors import GameError, NotFiniteError, ParameterError, ScenarioError, ShapeError, UavgamesError
from uavgames.pursuit.env import AGENTS, MissingExtraError, PursuitEvasionEnv

PE_5_4 = {"lam_p": 5.0, "lam_e": 4.0, "Q": [3.0, 3.0, 3.0], "R_p": [0.1, 0.1, 0.1], "R_e": [0.125, 0.125, 0.125]}
#: playing the Nash policies as zero-order-hold actions is a first-order scheme: measured 5.0e-4 at dt = 10 ms
ZOH_REL_TOL = 2e-3


def _env(**kw) -> PursuitEvasionEnv:
    return PursuitEvasionEnv(**{**PE_5_4, **kw})


def _play(env: PursuitEvasionEnv, act) -> tuple[dict, dict, float]:
    """Play ``act(obs) -> actions`` to the end; ``(last obs, last info, evader's return)``."""
    obs, info = env.reset()
    ret = 0.0
    while env.agents:
        obs, rew, _term, _trunc, info = env.step(act(obs))
        ret += rew["evader"]
    return obs, info, ret


@pytest.fixture(scope="module")
def cli_capture_time(tmp_path_factory) -> float:
    res = CliRunner().invoke(app, ["run", "pe-5-4", "--json", "--out", str(tmp_path_factory.mktemp("pe54"))])
    assert res.exit_code == 0, res.stdout
    out = loads_strict(res.stdout)
    assert out["exit_reason"] == "captured"
    return out["metrics"]["capture_time_s"]


# -- PettingZoo API ---------------------------------------------------------------------------
@pytest.mark.parametrize("kw", [{"t_final": 0.5}, {"start_half_width": 0.4, "t_final": 2.0}],
                         ids=["time-limit", "captures"])
def test_pettingzoo_parallel_api_test_passes_without_warnings(kw):
    env = _env(**kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the API test reports problems as warnings
        parallel_api_test(env, num_cycles=300)
    assert env.possible_agents == list(AGENTS) == ["pursuer", "evader"]


def test_spaces_and_observation_layout():
    env = PursuitEvasionEnv.from_scenario("pe-5-4")
    for agent, lam in zip(AGENTS, (5.0, 4.0)):
        box = env.action_space(agent)
        assert box.shape == (3,) and np.all(box.low == -lam) and np.all(box.high == lam)
        assert env.observation_space(agent).shape == (9,)
    obs, infos = env.reset()
    np.testing.assert_array_equal(obs["pursuer"], [-2.0, -1.5, -1.0, 0.0, 0.0, 0.0, 2.0, 1.5, 1.0])
    np.testing.assert_array_equal(obs["evader"], obs["pursuer"])
    assert env.observation_space("evader").contains(obs["evader"])
    np.testing.assert_array_equal(env.state(), [0.0, 0.0, 0.0, 2.0, 1.5, 1.0])
    assert infos["pursuer"]["t"] == 0.0 and infos["pursuer"]["distance"] == pytest.approx(np.sqrt(7.25))
    assert (env.dt, env.t_final, env.capture_radius) == (0.01, 20.0, 0.25)


# -- the exact Nash play against `uavgames run pe-5-4` ------------------------------------------
@pytest.fixture(scope="module")
def nash_play():
    """The exact Nash policies played in closed loop from pe-5-4's start: (env, delta0, last obs, info, return)."""
    env = PursuitEvasionEnv.from_scenario("pe-5-4")
    pol_p, pol_e = env.exact_value.policies()
    d0 = env.reset()[0]["pursuer"][:3]
    obs, info, ret = _play(env, lambda _obs: {"pursuer": pol_p, "evader": pol_e})
    return env, d0, obs, info["pursuer"], ret


def test_nash_policies_in_the_env_give_the_cli_capture_time(nash_play, cli_capture_time):
    env, _, obs, info, _ = nash_play
    t_c = info["capture_time_s"]
    assert info["integrator"] == "rk4"
    # closed-loop steps are steps of simulate_kinematic: the same floating-point operations (measured: equal)
    assert abs(t_c - cli_capture_time) <= 1e-12 * cli_capture_time
    assert env.t == t_c and np.linalg.norm(obs["pursuer"][:3]) == pytest.approx(0.25, rel=1e-12)


def test_nash_policies_as_zero_order_hold_actions_agree_to_first_order(cli_capture_time):
    env = PursuitEvasionEnv.from_scenario("pe-5-4")
    ev = env.exact_value

    def act(obs):
        v_p, v_e = ev.velocities(obs["pursuer"][:3])
        return {"pursuer": v_p, "evader": v_e}

    _, info, _ = _play(env, act)
    assert info["pursuer"]["integrator"] == "exact"
    assert abs(info["pursuer"]["capture_time_s"] - cli_capture_time) <= ZOH_REL_TOL * cli_capture_time


def test_nash_return_is_the_drop_of_the_exact_value(nash_play):
    env, d0, obs, _, ret = nash_play
    V = env.exact_value.value
    drop = float(V(d0) - V(obs["pursuer"][:3]))
    assert abs(ret - drop) <= 1e-8 * drop  # Simpson on RK4 states, O(dt^4); measured 7e-10


# -- rewards ------------------------------------------------------------------------------------
def test_rewards_are_zero_sum_and_the_integrated_running_cost():
    env = _env(t_final=1.0)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    while env.agents:
        acts = {a: rng.uniform(-6.0, 6.0, 3) for a in AGENTS}
        _, rew, _, _, _ = env.step(acts)
        assert rew["pursuer"] + rew["evader"] == 0.0
    env.reset(options={"xi_p0": [1.0, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    _, rew, _, _, _ = env.step({"pursuer": np.zeros(3), "evader": np.zeros(3)})
    assert rew["evader"] == pytest.approx(3.0 * 0.01, rel=1e-14)  # delta'Q delta dt, no input cost
    # pursuer at full speed along x towards the evader: int_0^dt 3 (1 - 5 t)^2 dt + U_p dt
    env.reset(options={"xi_p0": [1.0, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    _, rew, _, _, _ = env.step({"pursuer": [-5.0, 0.0, 0.0], "evader": np.zeros(3)})
    dt = 0.01
    state = 3.0 * (dt - 5.0 * dt ** 2 + 25.0 * dt ** 3 / 3.0)
    u_p = 0.1 * 5.0 * 2.0 * np.log(2.0)  # r lam [(1+x)log(1+x) + (1-x)log(1-x)] at |x| = 1
    assert rew["pursuer"] == pytest.approx(-(state + u_p * dt), rel=1e-13)


# -- resets ---------------------------------------------------------------------------------------
def test_seeded_resets_are_reproducible_and_drawn_from_the_cube():
    a, b = _env(start_half_width=3.0), _env(start_half_width=3.0)
    first = [a.reset(seed=11)[0]["pursuer"]] + [a.reset()[0]["pursuer"] for _ in range(3)]
    second = [b.reset(seed=11)[0]["pursuer"]] + [b.reset()[0]["pursuer"] for _ in range(3)]
    for x, y in zip(first, second):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a.reset(seed=12)[0]["pursuer"], first[0])
    for obs in first:
        assert np.all(np.abs(obs[3:]) <= 3.0) and np.linalg.norm(obs[:3]) > 0.25
        np.testing.assert_array_equal(obs[:3], obs[3:6] - obs[6:])


def test_reset_options_set_the_start_and_are_checked():
    env = PursuitEvasionEnv.from_scenario("pe-5-4")
    obs, _ = env.reset(seed=1, options={"xi_p0": [1.0, 2.0, 3.0], "xi_e0": [0.0, 0.0, 0.0]})
    np.testing.assert_array_equal(obs["pursuer"][3:], [1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(env.reset()[0]["pursuer"][3:6], [0.0, 0.0, 0.0])  # the scenario's start again
    with pytest.raises(ParameterError, match="both"):
        env.reset(options={"xi_p0": [1.0, 2.0, 3.0]})
    with pytest.raises(GameError, match="start captured"):
        env.reset(options={"xi_p0": [0.1, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    with pytest.raises(NotFiniteError):
        env.reset(options={"xi_p0": [np.nan, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    with pytest.raises(ShapeError):
        env.reset(options={"xi_p0": [1.0, 0.0], "xi_e0": [0.0, 0.0]})
    rand = PursuitEvasionEnv.from_scenario("pe-5-4", random_start=True)
    assert not np.array_equal(rand.reset(seed=0)[0]["pursuer"][3:6], [0.0, 0.0, 0.0])


# -- actions, capture, truncation -----------------------------------------------------------------
def test_actions_beyond_the_bounds_are_clipped():
    env = _env()
    env.reset(options={"xi_p0": [0.0, 0.0, 0.0], "xi_e0": [10.0, 10.0, 10.0]})
    obs, rew, _, _, _ = env.step({"pursuer": [100.0, -100.0, 1.0], "evader": [-1e9, 7.0, 0.5]})
    np.testing.assert_allclose(obs["pursuer"][3:6], [0.05, -0.05, 0.01], rtol=1e-14)
    np.testing.assert_allclose(obs["pursuer"][6:], [10.0 - 0.04, 10.04, 10.005], rtol=1e-14)
    assert np.isfinite(rew["pursuer"])
    with pytest.raises(NotFiniteError):
        env.step({"pursuer": [np.nan, 0.0, 0.0], "evader": np.zeros(3)})
    with pytest.raises(ShapeError):
        env.step({"pursuer": np.zeros(2), "evader": np.zeros(3)})
    with pytest.raises(ParameterError, match="evader"):
        env.step({"pursuer": np.zeros(3)})


def test_capture_terminates_both_agents_at_the_exact_crossing():
    env = _env()
    env.reset(options={"xi_p0": [1.0, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    steps = 0
    while env.agents:
        obs, rew, term, trunc, info = env.step({"pursuer": [-5.0, 0.0, 0.0], "evader": [1.0, 0.0, 0.0]})
        steps += 1
    # closing speed 6 m/s from 1 m to 0.25 m: t = 0.125 s, inside the 13th step
    assert steps == 13 and term == {"pursuer": True, "evader": True} and trunc == {"pursuer": False, "evader": False}
    assert info["pursuer"]["capture_time_s"] == pytest.approx(0.125, rel=1e-13) and env.t == pytest.approx(0.125)
    assert obs["pursuer"][0] == pytest.approx(0.25, rel=1e-13) and env.agents == []
    assert rew["pursuer"] + rew["evader"] == 0.0
    with pytest.raises(ParameterError, match="reset"):
        env.step({"pursuer": np.zeros(3), "evader": np.zeros(3)})


def test_a_pass_through_the_capture_ball_within_one_step_is_a_capture():
    env = _env(dt=1.0, t_final=10.0)
    env.reset(options={"xi_p0": [-2.0, 0.1, 0.0], "xi_e0": [2.0, 0.0, 0.0]})
    _, _, term, _, info = env.step({"pursuer": [5.0, 0.0, 0.0], "evader": [-1.0, 0.0, 0.0]})
    assert term["pursuer"] and 0.0 < info["pursuer"]["capture_time_s"] < 1.0


def test_the_time_limit_truncates_both_agents():
    env = _env(dt=0.01, t_final=0.055)
    env.reset(options={"xi_p0": [5.0, 0.0, 0.0], "xi_e0": [0.0, 0.0, 0.0]})
    steps = 0
    while env.agents:
        _, rew, term, trunc, info = env.step({"pursuer": np.zeros(3), "evader": np.zeros(3)})
        steps += 1
    assert steps == 6 and env.t == 0.055 and all(trunc.values()) and not any(term.values())
    assert rew["evader"] == pytest.approx(3.0 * 25.0 * 0.005, rel=1e-12)  # the shortened last step
    assert "capture_time_s" not in info["pursuer"]


def test_render_ansi():
    env = _env(render_mode="ansi")
    env.reset(seed=0)
    assert env.render().startswith("t = 0.0000 s")
    assert _env().render() is None


# -- construction errors --------------------------------------------------------------------------
@pytest.mark.parametrize("kw, error", [
    ({"lam_p": 4.0, "lam_e": 4.0}, GameError),
    ({"lam_p": 3.0}, GameError),
    ({"lam_p": float("nan")}, ParameterError),
    ({"lam_e": -1.0}, ParameterError),
    ({"Q": [3.0, float("nan"), 3.0]}, NotFiniteError),
    ({"R_p": [0.1, 0.1]}, ShapeError),
    ({"dt": float("nan")}, NotFiniteError),
    ({"dt": 0.0}, ParameterError),
    ({"dt": 1.0, "t_final": 0.5}, ParameterError),
    ({"capture_radius": float("inf")}, NotFiniteError),
    ({"start_half_width": 0.1}, ParameterError),
    ({"render_mode": "human"}, ParameterError),
    ({"start": ([0.0, 0.0, 0.0], [0.1, 0.0, 0.0])}, GameError),
    ({"start": ([0.0, 0.0, 0.0], [np.nan, 0.0, 0.0])}, NotFiniteError),
])
def test_bad_construction_raises_named_errors(kw, error):
    with pytest.raises(error) as info:
        _env(**kw)
    assert isinstance(info.value, UavgamesError)


def test_from_scenario_needs_a_pursuit_scenario():
    with pytest.raises(ScenarioError, match="pursuit"):
        PursuitEvasionEnv.from_scenario("single-circle")
    env = PursuitEvasionEnv.from_scenario("pe-5-4", ["game.lambda_e=4.5", "sim.t_final=3.0"])
    assert env.game.lam_e == 4.5 and env.t_final == 3.0


# -- the optional extra ---------------------------------------------------------------------------
def test_importing_uavgames_pursuit_loads_no_pettingzoo():
    code = ("import sys, uavgames.pursuit, uavgames.pursuit.kind; "
            "print(sorted(m for m in ('pettingzoo', 'gymnasium', 'uavgames.pursuit.env') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "[]"


def test_without_the_extra_the_import_names_it():
    code = ("import sys; sys.modules['pettingzoo'] = None\n"
            "try:\n    import uavgames.pursuit.env\nexcept ImportError as e:\n"
            "    print(type(e).__name__, e)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.startswith(MissingExtraError.__name__) and "uavgames[rl]" in out
