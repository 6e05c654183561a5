"""Shared parameters of the seed's chapter-3 examples (section 3.6) for tests/pursuit."""

from __future__ import annotations

import numpy as np

#: pe-5-4: lambda_p = 5, lambda_e = 4, Q = 3 I, R_p = 0.1 I, R_e = 0.125 I, r_p + r_e = 0.25 m (3 axes).
PE_5_4 = {"lam_p": 5.0, "lam_e": 4.0, "Q": 3.0 * np.eye(3), "R_p": 0.1 * np.eye(3), "R_e": 0.125 * np.eye(3)}
#: pe-10-9 (text of section 3.6); the caption of Fig. 19 says 10/8.
PE_10_9 = dict(PE_5_4, lam_p=10.0, lam_e=9.0)
PE_10_8 = dict(PE_5_4, lam_p=10.0, lam_e=8.0)
CAPTURE_RADIUS = 0.25
#: Our documented initial condition: pursuer at the origin, evader at (3, -2, 1) m.
DELTA0 = np.array([-3.0, 2.0, -1.0])


def params(game: dict) -> tuple:
    """Positional (lam_p, lam_e, Q, R_p, R_e)."""
    return game["lam_p"], game["lam_e"], game["Q"], game["R_p"], game["R_e"]


SEED_GAMES = {"pe-5-4": PE_5_4, "pe-10-9": PE_10_9, "pe-10-8": PE_10_8}


def log_cosh_oracle(x):
    """log cosh written independently of the package: Taylor series below 0.1, log(cosh) below 300, |x| - log 2."""
    x = np.abs(np.asarray(x, dtype=float))
    x2 = x * x
    series = x2 * (1 / 2 - x2 * (1 / 12 - x2 * (1 / 45 - x2 * (17 / 2520 - x2 * (31 / 14175 - x2 * 691 / 467775)))))
    mid = np.log(np.cosh(np.minimum(x, 300.0)))
    return np.where(x < 0.1, series, np.where(x < 300.0, mid, x - np.log(2.0)))
