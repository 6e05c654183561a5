"""Rows of ``uavgames reproduce`` for chapter 4 (F-16 example, section 4.4).

Each row is a :class:`~uavgames.core.verdict.Row`: ``experiment``, ``seed``
(what the seed claims), ``ours`` (what we computed), ``check`` (the
independent check) and a :class:`~uavgames.core.verdict.Verdict` computed here.

Verdict rules (stated once):

* printed matrices (4.58)-(4.59) are rounded to 4 decimals, so they *hold* when
  every entry of ours is within half a unit of the last digit (5e-5) and
  *differ* otherwise;
* an algorithm *holds* when it reaches the Nash gain of the verified GARE
  (to 1e-8 for the model-based ones, 1e-4 for the learners), and *fails* otherwise;
* a printed gamma* *holds* when one of our critical levels equals it to the
  printed 2 decimals (within 5e-3) and *differs* otherwise; the row names the
  definition that matches.
"""

from __future__ import annotations

import re
from functools import lru_cache
from typing import Callable

import numpy as np

from uavgames.core.verdict import DIFFERS, FAILS, HOLDS, Row
from uavgames.errors import UavgamesError
from uavgames.hinf.designs import alg1, alg2, nash
from uavgames.hinf.gamma_star import critical_levels
from uavgames.hinf.learning import alg4, collect_data
from uavgames.hinf.plant import f16_lateral
from uavgames.hinf.schema import LearningConfig
from uavgames.hinf.workflow import design
from uavgames.linalg import solve_gare_hamiltonian
from uavgames.models import f16_lateral as f16

__all__ = ["rows", "EXPERIMENTS"]


@lru_cache(maxsize=1)
def _f16():
    pl = f16_lateral()
    dn = nash(pl)
    ham = solve_gare_hamiltonian(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma)
    return pl, dn, alg1(pl), alg2(pl), ham


def _row(experiment, seed, ours, check, verdict) -> Row:
    return Row(experiment, seed, ours, check, verdict, equation=_equation(experiment), scenario="hinf-f16")


def _equation(experiment: str) -> str:
    """The seed equations named in an experiment title, e.g. ``(4.58)`` or ``(4.33)-(4.35)``."""
    return ", ".join(re.findall(r"\(\d\.\d+\)(?:-\(\d\.\d+\))?", experiment)) or "section 4.4"


def row_k_nash() -> Row:
    pl, dn, a1, a2, ham = _f16()
    diff = float(np.max(np.abs(dn.K - f16.K_NASH_SEED)))
    k_ham = ham.K @ pl.Cplus
    agree = max(float(np.max(np.abs(x - dn.K))) for x in (a1.K, a2.K, k_ham))
    i, j = np.unravel_index(np.argmax(np.abs(dn.K - f16.K_NASH_SEED)), dn.K.shape)
    return _row("hinf (4.58) Nash OPFB gain K_o, F-16",
                "K_o = R^-1 B'P C+ printed to 4 decimals, e.g. K[2,3] = "
                f"{f16.K_NASH_SEED[i, j]:.4f}",
                f"max |K_ours - K_seed| = {diff:.2e} (largest at [{i + 1},{j + 1}]: ours {dn.K[i, j]:.4f}); "
                f"GARE residual {dn.extras['gare_residual']:.1e}",
                f"nash, alg1, alg2 and the Hamiltonian GARE solver agree to {agree:.1e}",
                (HOLDS if diff <= 5e-5 else DIFFERS) if agree <= 1e-8 else FAILS)


def row_n_nash() -> Row:
    pl, dn, a1, _, ham = _f16()
    diff = float(np.max(np.abs(dn.N - f16.N_NASH_SEED)))
    agree = float(np.max(np.abs(a1.N - dn.N)))
    i, j = np.unravel_index(np.argmax(np.abs(dn.N - f16.N_NASH_SEED)), dn.N.shape)
    return _row("hinf (4.59) Nash OPFB disturbance gain N_o, F-16",
                f"N_o = gamma^-2 D'P C+ printed to 4 decimals, e.g. N[{i + 1},{j + 1}] = {f16.N_NASH_SEED[i, j]:.4f}",
                f"max |N_ours - N_seed| = {diff:.2e} (ours N[{i + 1},{j + 1}] = {dn.N[i, j]:.6f})",
                f"alg1's N agrees with nash to {agree:.1e}",
                (HOLDS if diff <= 5e-5 else DIFFERS) if agree <= 1e-8 else FAILS)


def _row_model_based(which: str) -> Row:
    pl, dn, a1, a2, _ = _f16()
    res = a1 if which == "alg1" else a2
    dk = float(np.max(np.abs(res.K - dn.K)))
    dp = float(np.linalg.norm(res.P - dn.P) / np.linalg.norm(dn.P))
    title = ("Algorithm 1 (4.33)-(4.35), F0 of (4.60)" if which == "alg1"
             else "Algorithm 2 (4.36)-(4.37), F0 of (4.60)")
    ok = res.converged and dk <= 1e-8 and res.certificate.stable and res.certificate.stable_worst_case
    return _row(f"hinf {title}", "converges to the Nash gains (4.58)-(4.59) (Figs 22-23)",
                f"{res.iterations} iterations, max |K - K_nash| = {dk:.1e}, ||P - P_gare||/||P|| = {dp:.1e}",
                f"GARE residual {res.extras['gare_residual']:.1e}; closed loop max Re eig "
                f"{res.certificate.max_real_eig:.3f} (d = 0), {res.certificate.max_real_eig_worst_case:.3f} (worst case)",
                HOLDS if ok else FAILS)


def row_alg1() -> Row:
    return _row_model_based("alg1")


def row_alg2() -> Row:
    return _row_model_based("alg2")


def row_alg3() -> Row:
    pl, dn, *_ = _f16()
    try:
        res = design(pl, "alg3", learning=LearningConfig(seed=0))
    except UavgamesError as exc:
        return _row("hinf Algorithm 3 (off-policy IRL, state data)", "converges to K_o of (4.58)",
                    f"{type(exc).__name__}: {exc}", "-", FAILS)
    dk = float(np.max(np.abs(res.K - dn.K)))
    return _row("hinf Algorithm 3 (off-policy IRL, state data), F0 of (4.60)",
                "converges to the Nash gain K_o (4.58) from data (Fig. 24)",
                f"{res.iterations} iterations from {res.extras['n_groups']} data groups "
                f"(minimum {res.extras['min_groups']}), max |K - K_nash| = {dk:.1e}",
                f"learner saw data only; least-squares residual {res.extras['ls_residual']:.1e}, "
                f"condition {res.extras['ls_condition']:.1e}",
                HOLDS if dk <= 1e-4 else FAILS)


def row_alg4() -> Row:
    pl, *_ = _f16()
    cfg = LearningConfig(seed=0, k=f16.K_ALG4)
    try:
        res = design(pl, "alg4", learning=cfg)
    except UavgamesError as exc:
        return _row("hinf Algorithm 4 (output data only)", f"||K* - F~ O|| = {f16.ALG4_ERROR_SEED}",
                    f"{type(exc).__name__}: {exc}", "-", FAILS)
    err = res.extras["FO_error_vs_Kstar_2norm"]
    # the seed's literal formulation: n derivative blocks, full P~ (4.45)-(4.47)
    pl4 = pl.with_(Q=cfg.k * pl.C.T @ pl.C)
    rng = np.random.default_rng(0)
    data = collect_data(pl4, pl.F0, None, cfg.T, 2 * 45, rng, measure="output")
    literal = "solved"
    for kwargs, label in (({"n_blocks": pl.n}, f"n_blocks = n = {pl.n}"), ({"reduce": False}, "full P~")):
        try:
            alg4(data, pl.R, pl.gamma, cfg.k, f16.K0_SEED, pl.n, **kwargs)
        except UavgamesError as exc:
            literal = f"{label}: {type(exc).__name__}" if literal == "solved" else literal + f"; {label}: {type(exc).__name__}"
    ok = err < f16.ALG4_ERROR_SEED
    return _row("hinf Algorithm 4 (output data only), Q = 0.05 C'C",
                f"||K* - F~ O||_2 = {f16.ALG4_ERROR_SEED} ('almost the same')",
                f"||K* - F~ O||_2 = {err:.1e} with nu = {res.extras['n_blocks']} derivative blocks, "
                f"{res.iterations} iterations, {res.extras['n_groups']} groups",
                f"seed's literal Y = [y..y^(n-1)] / full P~: {literal}",
                (DIFFERS if literal != "solved" else HOLDS) if ok else FAILS)


@lru_cache(maxsize=1)
def _levels():
    pl, *_ = _f16()
    return critical_levels(pl)


def _match(value: float, lv) -> list[str]:
    cands = {"GARE gamma*": lv.gare, "B R^-1 B' >= 2 gamma^-2 D D'": lv.sufficient,
             "B R^-1 B' >= gamma^-2 D D'": lv.theorem6, "L2 gain of the Nash OPFB loop": lv.opfb_l2_gain,
             "smallest gamma with OPFB L2 gain <= gamma": lv.opfb_crossing}
    return [k for k, v in cands.items() if v is not None and abs(v - value) <= 5e-3]


def _levels_text(lv) -> str:
    return (f"GARE gamma* = {lv.gare:.4f}; B R^-1 B' >= 2 gamma^-2 DD' from {lv.sufficient:.4f}; "
            f"Theorem 6 condition from {lv.theorem6:.4f}; Nash OPFB L2 gain {lv.opfb_l2_gain:.4f}; "
            f"OPFB L2 gain <= gamma from {lv.opfb_crossing:.4f}")


def row_gamma_star() -> Row:
    lv = _levels()
    hits = _match(f16.GAMMA_STAR_SEED, lv)
    return _row("hinf gamma* 'of Theorems 6 and 11', F-16", f"gamma* = {f16.GAMMA_STAR_SEED}", _levels_text(lv),
                "matches: " + (", ".join(hits) if hits else "none") + " (to 5e-3)",
                HOLDS if ("GARE gamma*" in hits or "B R^-1 B' >= gamma^-2 D D'" in hits) else DIFFERS)


def row_gamma_star_kleinman() -> Row:
    pl, *_ = _f16()
    lv = _levels()
    hits = _match(f16.GAMMA_STAR_KLEINMAN_SEED, lv)
    g_low = 1.05 * lv.gare
    conv = []
    for name, fn in (("alg1", alg1), ("alg2", alg2)):
        try:
            r = fn(pl.with_(gamma=g_low))
            conv.append(f"{name} converges ({r.iterations} it.)")
        except UavgamesError as exc:
            conv.append(f"{name}: {type(exc).__name__}")
    return _row("hinf gamma* 'for the Kleinman-based Algorithms 1-4', F-16",
                f"gamma* = {f16.GAMMA_STAR_KLEINMAN_SEED} (from B R^-1 B' >= 2 gamma^-2 D D')",
                f"smallest gamma with B R^-1 B' >= 2 gamma^-2 DD': {lv.sufficient:.4f}; at gamma = {g_low:.4f} "
                f"(1.05 GARE gamma*): " + ", ".join(conv),
                "matches: " + (", ".join(hits) if hits else "none") + " (to 5e-3)",
                HOLDS if "B R^-1 B' >= 2 gamma^-2 D D'" in hits else DIFFERS)


EXPERIMENTS: dict[str, Callable[[], Row]] = {
    "hinf-4.58": row_k_nash,
    "hinf-4.59": row_n_nash,
    "hinf-alg1": row_alg1,
    "hinf-alg2": row_alg2,
    "hinf-alg3": row_alg3,
    "hinf-alg4": row_alg4,
    "hinf-gamma-star": row_gamma_star,
    "hinf-gamma-star-kleinman": row_gamma_star_kleinman,
}


def rows() -> list[Row]:
    """All chapter-4 rows, in the order of EXPERIMENTS."""
    return [fn() for fn in EXPERIMENTS.values()]
