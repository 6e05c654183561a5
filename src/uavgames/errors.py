"""Named errors raised by uavgames.

Every error subclasses a built-in exception (mostly ``ValueError``) so that
generic handlers keep working, and every message says what was wrong *and*
what to change.  Nothing in uavgames returns NaN or a silently wrong answer
instead of raising one of these.
"""

from __future__ import annotations


class UavgamesError(Exception):
    """Base class of all uavgames errors."""


class ShapeError(UavgamesError, ValueError):
    """An array has the wrong shape, or two arrays do not fit together."""


class NotFiniteError(UavgamesError, ValueError):
    """An input contains NaN or infinity."""


class NotStabilizableError(UavgamesError, ValueError):
    """(A, B) is not stabilizable, so no stabilizing feedback exists."""


class NotDetectableError(UavgamesError, ValueError):
    """(A, Q) is not detectable, so a Riccati solution need not be stabilizing."""


class RiccatiError(UavgamesError, ValueError):
    """A Riccati equation has no stabilizing (and, where required, PSD) solution,
    or a solver returned one that fails its own checks."""


class LyapunovError(UavgamesError, ValueError):
    """A Lyapunov equation is singular or its solution fails its checks."""


class NotStabilizingError(UavgamesError, ValueError):
    """A gain that must stabilize the plant does not."""


class ConvergenceError(UavgamesError, RuntimeError):
    """An iteration did not converge within its iteration budget."""


class NotPositiveDefiniteError(UavgamesError, ValueError):
    """A matrix that must be symmetric positive (semi)definite is not."""


class GraphError(UavgamesError, ValueError):
    """A communication graph is malformed or violates an assumption
    (e.g. Assumption 2: a spanning tree rooted at the leader)."""


class SingularAttitudeError(UavgamesError, ValueError):
    """A desired force cannot be realised by a thrust along body z with roll and
    pitch in (-pi/2, pi/2) (seed eqs. 2.9-2.13)."""


class RateError(UavgamesError, ValueError):
    """Sample rates that do not fit together (e.g. a control period that is not a
    whole multiple of the integration step)."""


class ScenarioError(UavgamesError, ValueError):
    """A scenario file or override is invalid; the message names the field."""


class RankDeficientError(UavgamesError, ValueError):
    """A matrix that must have full (row or column) rank does not, e.g. the
    output matrix C passed to a right inverse C'(CC')^-1."""


class DelayError(UavgamesError, ValueError):
    """A time delay is negative, NaN or infinite (delays must be finite and >= 0)."""


class NotPersistentlyExcitingError(RankDeficientError):
    """Learning data do not determine the unknowns of a data-based (least-squares)
    policy evaluation: too few data groups, a rank-deficient regressor (not
    persistently exciting), or data that do not fit the regression they are
    used for (e.g. output derivatives that contain input terms)."""


class LinkModelError(UavgamesError, ValueError):
    """A communication-link specification (packet loss, delay model, leader
    acceleration policy) is invalid."""


class OutputError(UavgamesError, OSError):
    """An output folder or file cannot be used: ``--out`` is a file, lies under a file, is
    read-only or not writable, the disk filled up while writing, or a file name would
    leave the output folder."""


class OutputInUseError(OutputError):
    """The output folder is locked by another running ``uavgames run`` (its lock file is held)."""


class BudgetError(UavgamesError, ValueError):
    """A problem is larger than the documented budget (memory of the stored samples, or
    integration steps); the message gives the estimate, the budget and what to change."""


class AnalysisError(UavgamesError, RuntimeError):
    """An internal inconsistency between verdicts of one analysis, e.g. a delay margin that
    says "stable for every delay" next to roots that are not stable at the analysed delay;
    raised instead of printing contradicting answers (a bug to report, not an input error)."""


class ParameterError(UavgamesError, ValueError):
    """A parameter of a public function is out of its domain (a negative duration, an unknown
    variant, a count below 1, ...); the message says which and what is allowed."""


class GameError(UavgamesError, ValueError):
    """A pursuit-evasion game (seed chapter 3) has no finite smooth value or no capture: a
    condition of Theorem 2 fails (``lambda_p <= lambda_e``, or ``lambda_p / r_p <= lambda_e / r_e``
    on an axis), or the players start inside the capture radius; the message says which."""


class MissingExtraError(UavgamesError, ImportError):
    """An optional dependency of uavgames is not installed; the message names the extra to install."""


class DesignConditionError(UavgamesError, ValueError):
    """A design matrix violates a condition the theorem it relies on needs (e.g. Theorem 10's
    positive semidefinite ``Qtilde_i``)."""


class UnsupportedError(UavgamesError, NotImplementedError):
    """A configuration a fast or specialised path does not handle; the message names the path that does
    (e.g. ``uavgames.sim.quadsim.simulate`` for what ``uavgames.sim.fast`` does not compile)."""


class SweepError(ScenarioError):
    """A sweep specification (``uavgames sweep``) is invalid: a malformed, empty or duplicate ``--grid``,
    a grid value that fails the scenario's validation, ``--samples`` below 1, ...; the message names the key."""


class NoSeedFieldError(SweepError):
    """``--samples`` above 1 for a scenario kind that has no seed field to vary between samples."""


class SchedulerError(UavgamesError, ConnectionError):
    """A Dask scheduler (``uavgames sweep --scheduler``) cannot be reached or has no workers."""


class SweepMismatchError(OutputError):
    """A sweep's ``--out`` folder holds the table of a different sweep (another scenario, grid, samples or
    seed); rows of two sweeps are never mixed."""
