"""The result of the attractor search: the nonlinear critical speed, its bracket, the attractors
seen on the way down, the cost and where it came from."""

from __future__ import annotations

from dataclasses import dataclass, field

from .._aliases import with_new_keys
from ..results import Provenance, Status, to_jsonable
from ..units import ms_to_kmh

#: the columns of the attractor table, in order (SI, unit suffixes)
ROW_KEYS = ("speed_ms", "speed_kmh", "chain", "stage", "verdict", "motion", "amplitude_m", "lateral_max_m",
            "lateral_min_m", "equilibrium_y_m", "lean_m", "symmetric", "frequency_hz", "period_s", "lyapunov_per_s",
            "grazing_clearance_m", "grazing_surface", "grazing_contact", "simulated_s", "reason")


def row_of(rec: dict, chain: str) -> dict:
    """One row of the attractor table from a speed test's record (also one written before the
    generic key names)."""
    rec = with_new_keys(rec)
    r = {k: rec.get(k) for k in ROW_KEYS}
    r.update(speed_kmh=ms_to_kmh(rec["speed_ms"]), chain=chain, stage=rec["mode"])
    return to_jsonable(r)


@dataclass(frozen=True)
class NonlinearCriticalSpeedResult:
    """The lowest speed at which hunting, once started, persists (any attractor).

    Attributes
    ----------
    nonlinear_critical_speed_ms : float
        The fold of cycles by continuation where it agrees with the bracket (``method`` says
        so), else the middle of ``bracket_ms`` [m/s]; nan when not found (``status``).
    bracket_ms : tuple
        (low, high) [m/s]: hunting carried down from above persists at ``high`` and dies at
        ``low``, tested from the motion at ``high``; high - low <= the resolution. (nan, high)
        when hunting persists down to the bottom of the range.
    method : str
        'attractors' (stepped down-sweep from several starts, refined by k-section), or 'fold of
        cycles (continuation), confirmed by attractors' where ``fold_check`` agrees.
    resolution_ms : float
        The bracket width asked for [m/s].
    linear_critical_speed_ms : float
        ``railhopf.linear.critical_speed`` [m/s] (nan where there is none in its range).
    attractors : tuple of dict
        One row per tested speed (see ``ROW_KEYS``): speed, chain (the start that led to it),
        stage ('start', 'sweep', 'refine'), verdict, motion ('periodic', 'period-k',
        'quasi-periodic', 'chaotic', 'non-periodic' (not told apart), 'rest'), amplitude
        max|y - y_eq| [m], the extremes of the lateral channel (lateral_max/lateral_min) [m],
        lean (lateral_max + lateral_min - 2 y_eq) [m], symmetric (None: the parameter set has no
        left-right symmetry), frequency [Hz], period [s], largest Lyapunov exponent [1/s] where
        computed, smallest clearance to a grazing surface (a flange) [m] with that surface and
        whether one was touched.
    starts : tuple of dict
        Every start (kind, level, seed), its attractor at the top speed and the chain that
        follows it (each hunting start its own).
    fold_check : dict or None
        The fold of cycles by continuation (``railhopf.continuation.nonlinear_critical_speed``)
        where it was computed: speed, status, difference and whether the two agree (the fold
        within the bracket widened by the resolution).
    cost : dict
        wall_s, cpu_s (all workers), simulated_s, n_tests.
    status : Status
        SUCCESS; NOT_FOUND (no hunting at the top speed from any start, hunting down to the
        bottom of the range, or no linear critical speed to place the range at).
    message : str
    provenance : Provenance
    chains : tuple of dict
        One per hunting start: the lowest speed where it hunted, where it died, whether its
        bracket was refined (only the chains within one sweep step of the lowest are, and of
        chains that end their sweep on one periodic cycle only the first: ``same_attractor_as``
        names it, ``starts`` lists the starts it stands for) and the path of its bracket.
    """

    nonlinear_critical_speed_ms: float
    bracket_ms: tuple
    method: str
    resolution_ms: float
    linear_critical_speed_ms: float
    vmin_ms: float
    vmax_ms: float
    attractors: tuple
    starts: tuple
    fold_check: dict | None
    cost: dict
    status: Status
    message: str
    provenance: Provenance = field(repr=False, default=None)
    chains: tuple = ()

    @property
    def nonlinear_critical_speed_kmh(self) -> float:
        return ms_to_kmh(self.nonlinear_critical_speed_ms)

    @property
    def attractor_estimate_ms(self) -> float:
        """The attractor method's own answer, the middle of the bracket [m/s] (whatever ``method``)."""
        lo, hi = self.bracket_ms if len(self.bracket_ms) == 2 else (float("nan"), float("nan"))
        return 0.5 * (lo + hi)

    @property
    def lowest_attractor(self) -> dict | None:
        """The row of the bracket's top: the lowest speed down to which hunting persisted without
        a break (a test below the bracket that persisted after a death above it is not it)."""
        hi = self.bracket_ms[1] if len(self.bracket_ms) == 2 else float("nan")
        rows = [r for r in self.attractors if r["verdict"] == "persists" and r["speed_ms"] == hi]
        return rows[-1] if rows else None

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message, "method": self.method,
            "nonlinear_critical_speed_ms": self.nonlinear_critical_speed_ms,
            "nonlinear_critical_speed_kmh": self.nonlinear_critical_speed_kmh,
            "nonlinear_bracket_ms": list(self.bracket_ms), "resolution_ms": self.resolution_ms,
            "attractor_estimate_ms": self.attractor_estimate_ms,
            "linear_critical_speed_ms": self.linear_critical_speed_ms,
            "linear_critical_speed_kmh": ms_to_kmh(self.linear_critical_speed_ms),
            "vmin_ms": self.vmin_ms, "vmax_ms": self.vmax_ms,
            "lowest_attractor": self.lowest_attractor, "fold_check": self.fold_check,
            "starts": list(self.starts), "chains": list(self.chains), "attractors": list(self.attractors), "cost": self.cost,
            "provenance": self.provenance,
        })


__all__ = ["NonlinearCriticalSpeedResult", "ROW_KEYS", "row_of"]
