"""Figures checked through what they plot: every drawn line's data equals the result's arrays.

Each kind's figure writer is run on a small synthetic result (random arrays, so a swapped
component, agent or series shows); the Figure objects are caught just before they are saved
(each module's ``_save`` is replaced; containment exposes :func:`build_figures`) and their
``Line2D`` data compared with the arrays they should show.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import uavgames.hinf.figures as hfig
import uavgames.pursuit.figures as pfig
import uavgames.report.figures as rfig
from uavgames.containment.figures import MAX_LINES, build_figures
from uavgames.models.layout import EULER, N_STATE, POS
from uavgames.sim.result import ExitReason, SimResult


def _catch(monkeypatch, module) -> dict:
    """Replace ``module._save``: record each figure's line data by file name (writing the PNGs is
    what the other figure tests check; skipping it keeps this file fast)."""
    seen = {}

    def save(fig, path):
        seen[path.name] = [[_data(line) for line in ax.get_lines()] for ax in fig.axes]
        return path

    monkeypatch.setattr(module, "_save", save)
    return seen


def _data(line):
    if hasattr(line, "get_data_3d"):
        return tuple(np.asarray(a, float) for a in line.get_data_3d())
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


def _eq(got, *want):
    assert len(got) == len(want)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, np.asarray(w, float))


def _sim(k=30, n=3, seed=0) -> SimResult:
    rng = np.random.default_rng(seed)
    return SimResult(t=np.arange(k) * 0.02, states=rng.normal(size=(k, n, N_STATE)), pos_ref=rng.normal(size=(k, n, 3)),
                     vel_ref=rng.normal(size=(k, n, 3)), force_des=rng.normal(size=(k, n, 3)),
                     euler_des=rng.normal(size=(k, n, 3)), thrust=rng.uniform(4, 6, size=(k, n)),
                     torque=rng.normal(size=(k, n, 3)), rotor_speed=rng.uniform(300, 600, size=(k, n, 4)),
                     exit_reason=ExitReason.FINISHED, message="", dt=0.002, control_dt=0.02)


def test_tracking_figures_plot_the_result(monkeypatch, tmp_path):
    seen = _catch(monkeypatch, rfig)
    r = _sim()
    rfig.tracking_figures(r, tmp_path, prefix="x-")
    t, pos, ref = r.t, r.states[:, :, POS], r.pos_ref
    n = pos.shape[1]
    (path3d,) = seen["x-path3d.png"]
    assert len(path3d) == 2 * n
    for j in range(n):
        _eq(path3d[2 * j], *pos[:, j].T)
        _eq(path3d[2 * j + 1], *ref[:, j].T)
    for name, act, des in (("x-position.png", pos, ref),
                           ("x-attitude.png", np.degrees(r.states[:, :, EULER]), np.degrees(r.euler_des))):
        axes = seen[name]
        assert len(axes) == 3
        for c, lines in enumerate(axes):
            assert len(lines) == 2 * n
            for j in range(n):
                _eq(lines[2 * j], t, act[:, j, c])
                _eq(lines[2 * j + 1], t, des[:, j, c])
    axes = seen["x-controls.png"]
    for c in range(3):
        for j in range(n):
            _eq(axes[c][j], t, r.torque[:, j, c])
    for j in range(n):
        _eq(axes[3][j], t, r.thrust[:, j])


def test_formation_figures_plot_the_errors_and_the_seed_form(monkeypatch, tmp_path):
    seen = _catch(monkeypatch, rfig)
    r = _sim(seed=1)
    rng = np.random.default_rng(2)
    dde = SimpleNamespace(t=np.linspace(0, 5, 40), x=rng.normal(size=(40, 6)))
    rfig.formation_figures(r, tmp_path, prefix="f-", seed_form=dde)
    err = np.linalg.norm(r.pos_ref - r.states[:, :, POS], axis=-1)  # |xi_d - xi| per agent
    ((lines,),) = [seen["f-formation_error.png"]]
    assert len(lines) == 3
    for j in range(3):
        _eq(lines[j], r.t, err[:, j])
    ((seed_line,),) = seen["f-seed_form.png"]
    _eq(seed_line, dde.t, np.linalg.norm(dde.x, axis=1))


def _design(rng, iters, shape):
    return SimpleNamespace(history=[SimpleNamespace(K=rng.normal(size=shape), N=rng.normal(size=shape))
                                    for _ in range(iters)], extras={"n_groups": 7, "k": 0.05, "n_blocks": 2})


def test_hinf_figures_plot_the_run(monkeypatch, tmp_path):
    seen = _catch(monkeypatch, hfig)
    rng = np.random.default_rng(3)
    t = np.linspace(0, 10, 50)
    run = SimpleNamespace(t=t, y_open=rng.normal(size=(50, 4)), y_nash=rng.normal(size=(50, 4)),
                          y_alg4=rng.normal(size=(50, 4)), alg1=_design(rng, 5, (2, 3)), alg2=_design(rng, 4, (2, 3)),
                          alg3=_design(rng, 6, (2, 3)), alg4=_design(rng, 3, (2, 3)),
                          alg4_error=rng.uniform(0.1, 1, size=6))
    hfig.write_f16_figures(run, tmp_path)
    for name, y in (("fig20_open_loop.png", run.y_open), ("fig21_nash_worst_case.png", run.y_nash)):
        ((lines,),) = [seen[name]]
        assert len(lines) == 4
        for j in range(4):
            _eq(lines[j], t, y[:, j])

    def gains(lines, designs, attr):
        want = []
        for d in designs:
            H = np.array([getattr(h, attr) for h in d.history])
            want += [(np.arange(1, H.shape[0] + 1), H[:, i, j]) for i in range(H.shape[1]) for j in range(H.shape[2])]
        assert len(lines) == len(want)
        for got, w in zip(lines, want):
            _eq(got, *w)

    gains(seen["fig22_alg1_alg2_K.png"][0], [run.alg1, run.alg2], "K")
    gains(seen["fig23_alg1_N.png"][0], [run.alg1], "N")
    gains(seen["fig24_alg3_K.png"][0], [run.alg3], "K")
    top, bottom = seen["fig25_alg4.png"]
    for j in range(4):
        _eq(top[j], t, run.y_alg4[:, j])
    _eq(bottom[0], np.arange(1, 7), run.alg4_error)


@pytest.mark.parametrize("with_irl", [False, True])
def test_pursuit_figures_plot_the_game(monkeypatch, tmp_path, with_irl):
    seen = _catch(monkeypatch, pfig)
    rng = np.random.default_rng(4)
    k = 40
    xi_p, xi_e = rng.normal(size=(k, 1, 3)), rng.normal(size=(k, 1, 3))
    g = SimpleNamespace(t=np.linspace(0, 2, k), xi_p=xi_p, xi_e=xi_e, delta=xi_p - xi_e, v_p=rng.normal(size=(k, 1, 3)),
                        v_e=rng.normal(size=(k, 1, 3)), capture_radius=0.25)
    irl = None
    if with_irl:
        irl = SimpleNamespace(episode_weights=rng.normal(size=(9, 3)), W=np.zeros(3),
                              basis=SimpleNamespace(functions=["a", "b", "c"]))
    result = SimpleNamespace(game=g, config=SimpleNamespace(name="pg", title="PG"), message="m", irl=irl,
                             value=SimpleNamespace(game=SimpleNamespace(lam_p=5.0, lam_e=4.0)))
    pfig.pursuit_figures(result, tmp_path)
    ((paths,),) = [seen["pg-positions.png"]]
    _eq(paths[0], *xi_p[:, 0].T)
    _eq(paths[1], *xi_e[:, 0].T)
    ((dist,),) = [seen["pg-distance.png"]]
    _eq(dist[0], g.t, np.linalg.norm(xi_p[:, 0] - xi_e[:, 0], axis=1))
    np.testing.assert_array_equal(dist[1][1], [0.25, 0.25])  # the capture radius
    for j, lines in enumerate(seen["pg-velocities.png"]):
        _eq(lines[0], g.t, g.v_p[:, 0, j])
        _eq(lines[1], g.t, g.v_e[:, 0, j])
        assert sorted(float(line[1][0]) for line in lines[2:]) == [-5.0, -4.0, 4.0, 5.0]
    if with_irl:
        ((w,),) = [seen["pg-critic_weights.png"]]
        for i in range(3):
            _eq(w[i], np.arange(9), irl.episode_weights[:, i])
    else:
        assert "pg-critic_weights.png" not in seen


def test_containment_figures_plot_the_trajectory():
    rng = np.random.default_rng(5)
    k, n = 25, MAX_LINES + 2
    state = rng.normal(size=(k, n, 12))
    tr = SimpleNamespace(t=np.linspace(0, 3, k), leaders=rng.normal(size=(4, 6)), state=state,
                         positions=state[:, :, :3], xi=rng.normal(size=(k, n, 3)), euler=rng.normal(size=(k, n, 3)),
                         thrust=rng.uniform(4, 5, size=(k, n)))
    result = SimpleNamespace(trajectory=tr, config=SimpleNamespace(title="C", name="c"),
                             built=SimpleNamespace(sim=SimpleNamespace(tilt_limit=0.5),
                                                   params=SimpleNamespace(weight=4.58)),
                             hull_t=np.linspace(0, 3, 10), hull_distance=rng.uniform(0.01, 1, size=(10, n)))
    figs = build_figures(result)
    lines = [_data(x) for x in figs["paths"].axes[0].get_lines()]
    for i in range(n):  # every follower drawn in 3-D
        _eq(lines[i], *tr.positions[:, i].T)
    ring = np.vstack([tr.leaders[:, :3], tr.leaders[:1, :3]])
    _eq(lines[n], *ring.T)
    for j, ax in enumerate(figs["errors"].axes):
        got = [_data(x) for x in ax.get_lines()]
        assert len(got) == MAX_LINES
        for i in range(MAX_LINES):
            _eq(got[i], tr.t, tr.xi[:, i, j])
    series = (tr.euler[..., 1], tr.euler[..., 0], tr.euler[..., 2], tr.thrust)  # theta, phi, psi, thrust
    for ax, data in zip(figs["attitude"].axes, series):
        got = [_data(x) for x in ax.get_lines()]
        for i in range(MAX_LINES):
            _eq(got[i], tr.t, data[:, i])
    assert [float(x[1][0]) for x in (_data(y) for y in figs["attitude"].axes[3].get_lines()[MAX_LINES:])] == [4.58]
    got = [_data(x) for x in figs["hull"].axes[0].get_lines()]
    for i in range(MAX_LINES):
        _eq(got[i], result.hull_t, result.hull_distance[:, i])
