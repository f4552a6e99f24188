"""Linear stability of any model's equilibrium: eigen-analysis, critical speed, calibration.

A(V) = df/dx at the equilibrium (x = 0 for a vehicle on straight track; for the survey wheelset
the flange dead zone is inactive there and the yaw-damper slope is C1, so A(V) is exact,
docs/model.md). The *linear critical speed* is the lowest V > 0 at which the largest real part
of the eigenvalues of A(V) crosses zero: a Hopf bifurcation of the equilibrium when the crossing
pair is complex (hunting).

References: the survey (2012), Sect. 3; Wickens, *Fundamentals of Rail Vehicle Dynamics* (2003).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .compiled import linear as K
from .compiled.engines import engine
from .errors import ParameterError, closest
from .models.params import model_of
from .results import Provenance, Status
from .units import KMH_PER_MS, ms_to_kmh

#: default search range for the critical speed [m/s] (3.6 .. 720 km/h) and grid size
VMIN_DEFAULT = 1.0
VMAX_DEFAULT = 200.0
N_GRID_DEFAULT = 400
XTOL_DEFAULT = 1e-9


def _kernels(model):
    """(rhs, jac, zero_equilibrium, domain limits, d) for the entry points of the model's linear engine."""
    rhs, jac = engine(model).pointers[:2]
    return rhs, jac, model.zero_equilibrium, model.domain_limits(), model.dim


def _S(model):
    return engine(model).linear


def linear_matrix(params, speed: float) -> np.ndarray:
    """A(V): the analytic Jacobian at the equilibrium [SI], in the model's state order."""
    model = model_of(params)
    return _S(model).matrix_at(*_kernels(model), model.check_speed(speed), model.pack(params))


def spectral_abscissa(params, speed: float) -> float:
    """Largest real part of the eigenvalues of A(V) [1/s], each less 1e-11 |lambda| (an undamped
    mode's real part is rounding of either sign); > 0 means the equilibrium is unstable."""
    model = model_of(params)
    return float(_S(model).abscissa_at(*_kernels(model), model.check_speed(speed), model.pack(params)))


def _check_range(vmin, vmax, n_grid, model):
    vmin = model.check_speed(vmin, "vmin")
    vmax = model.check_speed(vmax, "vmax")
    if not vmax > vmin:
        raise ParameterError(f"vmax={vmax:g} m/s must be larger than vmin={vmin:g} m/s")
    if int(n_grid) < 3:
        raise ParameterError(f"n_grid={n_grid!r} is too small; use at least 3 grid speeds")
    return vmin, vmax, int(n_grid)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EigenResult:
    """Eigenvalues of A(V) over a speed grid (root-locus data).

    ``eigenvalues[k]`` are sorted by descending real part; ``eigenvectors[k][:, j]`` belongs to
    ``eigenvalues[k][j]``, normalised to unit 2-norm with its largest component real positive.
    """

    speeds_ms: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    provenance: Provenance
    status: Status = Status.SUCCESS

    @property
    def speeds_kmh(self) -> np.ndarray:
        return ms_to_kmh(self.speeds_ms)

    @property
    def max_real_part(self) -> np.ndarray:
        return self.eigenvalues.real.max(axis=1)

    def rows(self) -> list[dict]:
        rows = []
        for v, ev in zip(self.speeds_ms, self.eigenvalues):
            for j, lam in enumerate(ev):
                w = abs(lam)
                rows.append(
                    {
                        "speed_ms": float(v),
                        "speed_kmh": float(ms_to_kmh(v)),
                        "mode": j,
                        "real_per_s": float(lam.real),
                        "imag_rad_s": float(lam.imag),
                        "frequency_hz": float(abs(lam.imag) / (2 * math.pi)),
                        "damping_ratio": float(-lam.real / w) if w > 0 else float("nan"),
                    }
                )
        return rows

    def to_dict(self) -> dict:
        from .results import to_jsonable

        return to_jsonable(
            {"status": self.status, "variant": self.provenance.variant, "points": self.rows(), "provenance": self.provenance}
        )

    def to_csv(self, path) -> None:
        from .io import write_csv

        write_csv(path, self.rows())

    def plot(self, path=None, ax=None):
        from .plotting import root_locus_plot

        return root_locus_plot(self, path=path, ax=ax)


def _normalise(vec: np.ndarray) -> np.ndarray:
    v = vec / np.linalg.norm(vec)
    k = int(np.argmax(np.abs(v)))
    return v * (abs(v[k]) / v[k])


def eigen(params, speeds) -> EigenResult:
    """Eigenvalues and eigenvectors of A(V) for each speed in ``speeds`` [m/s]."""
    model = model_of(params)
    speeds = np.array([model.check_speed(v, "speeds") for v in np.atleast_1d(np.asarray(speeds, dtype=object))],
                      float)
    if speeds.size == 0:
        raise ParameterError("speeds is empty; give at least one speed > 0 m/s")
    p = model.pack(params)
    d = model.dim
    evs = np.empty((speeds.size, d), complex)
    vecs = np.empty((speeds.size, d, d), complex)
    for k, v in enumerate(speeds):
        w, V = np.linalg.eig(_S(model).matrix_at(*_kernels(model), v, p))
        order = np.lexsort((-w.imag, -w.real))
        evs[k] = w[order]
        vecs[k] = np.column_stack([_normalise(V[:, j]) for j in order])
    return EigenResult(speeds, evs, vecs, Provenance.of(params, speeds_ms=speeds))


# --- which eigenvalue to follow along a root locus ---------------------------------------------
#: a mode whose damping ratio stays below this at every speed is "undamped" (the Cooperrider frames'
#: pitch, 7.93 Hz, has zeta ~ 1e-8: no creep force acts on it); the hunting mode's is ~1e-2
UNDAMPED_ZETA = 1e-6


def undamped_everywhere(eigenvalues) -> list[float]:
    """Angular frequencies [rad/s] of the modes undamped at every speed (|zeta| below
    UNDAMPED_ZETA, at the same frequency to 1e-3): they sit on the imaginary axis whatever the
    speed, so the least-damped eigenvalue would show them and never the hunting mode."""
    def neutral(row):
        return [abs(lam.imag) for lam in row if abs(lam.real) <= UNDAMPED_ZETA * abs(lam)]

    rows = [neutral(row) for row in eigenvalues]
    out = []
    for w in sorted(set(rows[0])) if rows else ():
        if all(any(abs(x - w) <= 1e-3 * w + 1e-9 for x in r) for r in rows) and \
                not any(abs(w - o) <= 1e-3 * w + 1e-9 for o in out):
            out.append(w)
    return out


def least_damped(row, excluded) -> complex:
    """The eigenvalue with the largest real part (Im >= 0 of a pair) that is not an undamped mode of ``excluded``."""
    keep = [lam for lam in row if lam.imag >= 0 and not (
        abs(lam.real) <= UNDAMPED_ZETA * abs(lam) and any(abs(abs(lam.imag) - w) <= 1e-3 * w + 1e-9 for w in excluded))]
    return max(keep or list(row), key=lambda lam: lam.real)


def followed_mode(speeds, eigenvalues, lam_c: complex, vc: float) -> list:
    """The eigenvalue of the mode that crosses at ``vc`` (``lam_c`` there) at each speed: from the
    speed nearest vc outwards, at each speed the eigenvalue nearest the one at the previous speed."""
    speeds = list(speeds)
    order = sorted(range(len(speeds)), key=lambda k: speeds[k])
    start = min(range(len(order)), key=lambda i: abs(speeds[order[i]] - vc))
    out = [None] * len(speeds)

    def nearest(row, target):
        upper = [lam for lam in row if lam.imag >= 0] or list(row)
        return min(upper, key=lambda lam: abs(lam - target))

    out[order[start]] = nearest(eigenvalues[order[start]], lam_c)
    for step in (1, -1):
        prev = out[order[start]]
        i = start + step
        while 0 <= i < len(order):
            prev = out[order[i]] = nearest(eigenvalues[order[i]], prev)
            i += step
    return out


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CriticalSpeedResult:
    """Linear critical speed and the hunting mode at it.

    ``status`` is SUCCESS when a crossing was found; NOT_FOUND with ``stable_everywhere`` or
    ``unstable_everywhere`` set otherwise (all speed fields are then nan / None).
    ``kind`` is 'hopf' when a complex pair crosses (hunting) and 'divergence' for a real one.
    """

    critical_speed_ms: float
    frequency_hz: float
    wavelength_m: float
    restabilising_speed_ms: float
    eigenvalue: complex
    eigenvector: np.ndarray
    kind: str
    stable_everywhere: bool
    unstable_everywhere: bool
    search_range_ms: tuple[float, float]
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def critical_speed_kmh(self) -> float:
        return ms_to_kmh(self.critical_speed_ms)

    @property
    def restabilising_speed_kmh(self) -> float:
        return ms_to_kmh(self.restabilising_speed_ms)

    @property
    def omega_rad_s(self) -> float:
        return 2 * math.pi * self.frequency_hz

    def to_dict(self) -> dict:
        from .results import to_jsonable

        return to_jsonable(
            {
                "status": self.status,
                "message": self.message,
                "variant": self.provenance.variant,
                "critical_speed_ms": self.critical_speed_ms,
                "critical_speed_kmh": self.critical_speed_kmh,
                "frequency_hz": self.frequency_hz,
                "wavelength_m": self.wavelength_m,
                "restabilising_speed_ms": self.restabilising_speed_ms,
                "restabilising_speed_kmh": self.restabilising_speed_kmh,
                "kind": self.kind,
                "stable_everywhere": self.stable_everywhere,
                "unstable_everywhere": self.unstable_everywhere,
                "eigenvalue_real_per_s": self.eigenvalue.real,
                "eigenvalue_imag_rad_s": self.eigenvalue.imag,
                "search_range_kmh": [ms_to_kmh(v) for v in self.search_range_ms],
                "stats": self.stats,
                "provenance": self.provenance,
            }
        )


def critical_speed(
    params,
    *,
    vmin: float = VMIN_DEFAULT,
    vmax: float = VMAX_DEFAULT,
    n_grid: int = N_GRID_DEFAULT,
    xtol: float = XTOL_DEFAULT,
) -> CriticalSpeedResult:
    """Linear critical speed: lowest V in [vmin, vmax] [m/s] where max Re(eig A(V)) crosses 0.

    The spectral abscissa is sampled on ``n_grid`` equally spaced speeds and the first upward
    sign change is refined with Brent's method to ``xtol`` [m/s] (default 1e-9; the issue asks
    for 1e-6). A crossing between two grid speeds that re-crosses before the next grid point
    (an instability window narrower than (vmax-vmin)/n_grid) is not seen: refine n_grid.

    Returns a :class:`CriticalSpeedResult`; a range with no crossing is a NOT_FOUND status with
    ``stable_everywhere`` / ``unstable_everywhere``, never an exception.
    """
    model = model_of(params)
    vmin, vmax, n_grid = _check_range(vmin, vmax, n_grid, model)
    if not xtol > 0:
        raise ParameterError(f"xtol={xtol!r} must be > 0 m/s")
    p = model.pack(params)
    code, vc, vr, iters = _S(model).search(*_kernels(model), p, vmin, vmax, n_grid, float(xtol))
    prov = Provenance.of(params, vmin_ms=vmin, vmax_ms=vmax, n_grid=n_grid, xtol_ms=xtol)
    nan = float("nan")
    stats = {"n_grid": n_grid, "brent_iterations": int(iters)}
    rng = (vmin, vmax)
    if code != K.CS_FOUND:
        stable = code == K.CS_STABLE
        if code == K.CS_STABLE:
            msg = f"stable over the whole range searched ({ms_to_kmh(vmin):.4g}-{ms_to_kmh(vmax):.4g} km/h)"
        elif code == K.CS_UNSTABLE:
            msg = f"unstable over the whole range searched ({ms_to_kmh(vmin):.4g}-{ms_to_kmh(vmax):.4g} km/h)"
        else:
            msg = (f"unstable at the lowest speed searched ({ms_to_kmh(vmin):.4g} km/h); restabilises at "
                   f"{ms_to_kmh(vr):.6g} km/h and no later loss of stability in range")
        return CriticalSpeedResult(nan, nan, nan, float(vr), complex(nan, nan), np.full(model.dim, nan, complex),
                                   "none", stable, code == K.CS_UNSTABLE, rng, Status.NOT_FOUND, msg, prov, stats)
    A = _S(model).matrix_at(*_kernels(model), vc, p)
    if not np.all(np.isfinite(A)):
        # the scan saw "not stable" where Newton found no equilibrium (a vehicle in a curve whose
        # quasi-static equilibrium is lost, e.g. in flange contact at a high cant deficiency)
        msg = (f"no equilibrium found at {ms_to_kmh(vc):.6g} km/h (damped Newton from x = 0 and a speed "
               "homotopy did not converge); the equilibrium is stable below it in the range searched")
        return CriticalSpeedResult(nan, nan, nan, nan, complex(nan, nan), np.full(model.dim, nan, complex), "none",
                                   False, False, rng, Status.NEWTON_FAILED, msg, prov, {**stats, "v_lost_ms": float(vc)})
    w, V = np.linalg.eig(A)
    # the critical eigenvalue: the one that crosses. At the root its real part is ~0, but so is
    # that of an undamped mode (the Cooperrider frames' pitch, 7.93 Hz, Re ~ -1e-4 in a curve):
    # take the eigenvalue at vc nearest to the most unstable one just past the crossing; of a
    # complex pair, the member with Im > 0
    past = np.linalg.eigvals(_S(model).matrix_at(*_kernels(model), vc + max(10 * xtol, 1e-6 * abs(vc)), p))
    if np.all(np.isfinite(past)):
        target = past[np.argmax(past.real)]
        target = complex(target.real, abs(target.imag))
        j = int(np.argmin(np.abs(w - target)))
    else:
        cand = [k for k in range(model.dim) if abs(w[k].real - w.real.max()) < 1e-6 * max(1.0, abs(w).max())]
        pos = [k for k in cand if w[k].imag > 0]
        j = pos[0] if pos else int(np.argmax(w.real))
    if w[j].imag < 0:
        j = int(np.argmin(np.abs(w - np.conj(w[j]))))
    lam = complex(w[j])
    f = abs(lam.imag) / (2 * math.pi)
    if "curve_radius" in model.parameter_names and params.curve_radius:
        from .models.vehicle.builder import cant_deficiency

        # the uncompensated lateral acceleration in the track plane at the critical speed
        stats["cant_deficiency_m_s2"] = cant_deficiency(float(vc), params.curve_radius, params.cant, params.g)
    kind = "hopf" if f > 1e-9 else "divergence"
    msg = f"{'Hopf (hunting)' if kind == 'hopf' else 'divergence'} at {ms_to_kmh(vc):.6f} km/h"
    if np.isfinite(vr) and vr > vc:
        msg += f", restabilises at {ms_to_kmh(vr):.6g} km/h"
    elif np.isfinite(vr):
        # unstable at the lowest speeds searched (or within rounding of neutral: an undamped
        # mode's real part is ~1e-12 there), stable from vr up to vc: not a restabilisation
        msg += f" (stable from {ms_to_kmh(vr):.6g} km/h; unstable or neutral below)"
        stats["stable_from_ms"] = float(vr)
        vr = float("nan")
    return CriticalSpeedResult(
        float(vc), f, float(vc / f) if f > 0 else float("inf"), float(vr), lam, _normalise(V[:, j]), kind,
        False, False, rng, Status.SUCCESS, msg, prov, stats,
    )


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CalibrationResult:
    """Value of one parameter that gives a target linear critical speed."""

    name: str
    value: float
    target_speed_ms: float
    achieved_speed_ms: float
    bounds: tuple[float, float]
    status: Status
    provenance: Provenance

    def to_dict(self) -> dict:
        from .results import to_jsonable

        return to_jsonable(
            {
                "status": self.status,
                "name": self.name,
                "value": self.value,
                "target_speed_kmh": ms_to_kmh(self.target_speed_ms),
                "achieved_speed_kmh": ms_to_kmh(self.achieved_speed_ms),
                "target_speed_ms": self.target_speed_ms,
                "achieved_speed_ms": self.achieved_speed_ms,
                "bounds": list(self.bounds),
                "provenance": self.provenance,
            }
        )


def calibrate(
    params,
    name: str,
    target_speed: float,
    *,
    bounds: tuple[float, float] | None = None,
    n_scan: int = 41,
    rtol: float = 1e-12,
    **search,
) -> CalibrationResult:
    """Find the value of parameter ``name`` giving linear critical speed ``target_speed`` [m/s].

    ``bounds`` default to [value/10, value*10] around the current value. The bounds are scanned
    on ``n_scan`` log-spaced values and the sign change of Vc(value) - target closest to the
    current value is refined with Brent's method. Raises ParameterError when the target cannot
    be reached within the bounds (with the range of critical speeds that can).
    """
    model = model_of(params)
    allowed = model.valued_parameters
    if name not in allowed:
        raise ParameterError(f"cannot calibrate {name!r}{closest(name, allowed)}; allowed: {', '.join(allowed)}")
    target = model.check_speed(target_speed, "target_speed")
    v0 = float(getattr(params, name))
    if bounds is None:
        if v0 <= 0:
            raise ParameterError(f"{name}={v0:g}: give bounds=(lo, hi) explicitly to calibrate a parameter that is 0 or negative")
        bounds = (v0 / 10.0, v0 * 10.0)
    lo, hi = float(bounds[0]), float(bounds[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ParameterError(f"bounds=({lo:g}, {hi:g}) for {name} must be finite with lo < hi")

    def vc(value):
        r = critical_speed(params.replace(**{name: value}), **search)
        return r.critical_speed_ms if r.status.ok else float("nan")

    grid = np.geomspace(lo, hi, n_scan) if lo > 0 else np.linspace(lo, hi, n_scan)
    vals = np.array([vc(g) for g in grid])
    err = vals - target
    brackets = [k for k in range(n_scan - 1) if np.isfinite(err[k]) and np.isfinite(err[k + 1]) and err[k] * err[k + 1] <= 0]
    prov = Provenance.of(params, calibrated=name, target_speed_ms=target, bounds=[lo, hi])
    if not brackets:
        fin = vals[np.isfinite(vals)]
        reach = (f"critical speeds from {ms_to_kmh(fin.min()):.6g} to {ms_to_kmh(fin.max()):.6g} km/h" if fin.size
                 else "no critical speed in the search range")
        unit = next(p.unit for p in model.parameters if p.name == name)
        raise ParameterError(
            f"target critical speed {ms_to_kmh(target):.6g} km/h is not reachable by varying {name} in "
            f"[{lo:g}, {hi:g}] {unit}: that range gives {reach}"
        )
    k = min(brackets, key=lambda k: abs(math.log(grid[k] / v0)) if lo > 0 and v0 > 0 else abs(grid[k] - v0))
    if err[k] == 0:
        value = grid[k]
    elif err[k + 1] == 0:
        value = grid[k + 1]
    else:
        value = brentq(lambda v: vc(v) - target, grid[k], grid[k + 1], xtol=1e-14 * max(1.0, abs(grid[k])), rtol=rtol)
    achieved = vc(value)
    return CalibrationResult(name, float(value), target, float(achieved), (lo, hi), Status.SUCCESS, prov)


# ---------------------------------------------------------------------------------------------
def compare_variants(params, **search) -> dict:
    """Critical speed with the gyroscopic term and without it (Yang-Ahmadian), and the difference
    (survey wheelset only: the model must have both variants)."""
    model = model_of(params)
    if not {"gyroscopic", "yang-ahmadian"} <= set(model.variants):
        raise ParameterError(f"compare_variants compares the gyroscopic and Yang-Ahmadian variants; model "
                             f"{model.name!r} has variants {', '.join(model.variants)}")
    g = critical_speed(params.with_variant("gyroscopic"), **search)
    ya = critical_speed(params.with_variant("yang-ahmadian"), **search)
    diff = g.critical_speed_ms - ya.critical_speed_ms
    return {
        "gyroscopic": g,
        "yang-ahmadian": ya,
        "difference_ms": diff,
        "difference_kmh": ms_to_kmh(diff),
        "relative_difference": diff / ya.critical_speed_ms if ya.status.ok else float("nan"),
    }


@dataclass(frozen=True)
class CriticalSpeedMap:
    """Linear critical speed over a grid of two parameters (nan where none in range)."""

    name1: str
    values1: np.ndarray
    name2: str
    values2: np.ndarray
    critical_speed_ms: np.ndarray  # shape (len(values1), len(values2))
    provenance: Provenance
    status: Status = Status.SUCCESS

    @property
    def critical_speed_kmh(self) -> np.ndarray:
        return ms_to_kmh(self.critical_speed_ms)

    def rows(self) -> list[dict]:
        return [
            {self.name1: float(a), self.name2: float(b),
             "critical_speed_kmh": float(self.critical_speed_ms[i, j] * KMH_PER_MS)}
            for i, a in enumerate(self.values1)
            for j, b in enumerate(self.values2)
        ]

    def to_dict(self) -> dict:
        from .results import to_jsonable

        return to_jsonable({"status": self.status, "name1": self.name1, "name2": self.name2, "points": self.rows(),
                            "provenance": self.provenance})

    def plot(self, path=None, ax=None):
        from .plotting import critical_speed_map_plot

        return critical_speed_map_plot(self, path=path, ax=ax)


def critical_speed_map(
    params,
    name1: str,
    values1,
    name2: str,
    values2,
    *,
    vmin: float = VMIN_DEFAULT,
    vmax: float = VMAX_DEFAULT,
    n_grid: int = 200,
    xtol: float = 1e-6,
) -> CriticalSpeedMap:
    """Linear critical speed on the grid values1 x values2 of two parameters (compiled, parallel)."""
    model = model_of(params)
    vmin, vmax, n_grid = _check_range(vmin, vmax, n_grid, model)
    gridnames = model.valued_parameters
    for n in (name1, name2):
        if n not in gridnames:
            raise ParameterError(f"unknown parameter {n!r}{closest(n, gridnames)}; allowed: {', '.join(gridnames)}")
    if name1 == name2:
        raise ParameterError(f"name1 and name2 are both {name1!r}; a map needs two different parameters")
    v1 = np.atleast_1d(np.asarray(values1, float))
    v2 = np.atleast_1d(np.asarray(values2, float))
    # validate every value through the parameter object (ranges, finiteness)
    for n, vals in ((name1, v1), (name2, v2)):
        for x in (vals.min(), vals.max()):
            params.replace(**{n: float(x)})
        if not np.all(np.isfinite(vals)):
            raise ParameterError(f"values for {n} contain non-finite entries")
    A1, A2 = np.meshgrid(v1, v2, indexing="ij")
    P = packed_grid(params, {name1: A1.ravel(), name2: A2.ravel()})
    vc, _ = _S(model).critical_speed_batch(*_kernels(model), P, vmin, vmax, n_grid, float(xtol))
    return CriticalSpeedMap(name1, v1, name2, v2, vc.reshape(v1.size, v2.size),
                            Provenance.of(params, vmin_ms=vmin, vmax_ms=vmax, n_grid=n_grid, xtol_ms=xtol))


def packed_grid(params, columns: dict) -> np.ndarray:
    """Packed parameter vectors, one row per grid point: ``columns`` maps parameter names to equal-
    length arrays of values. Parameters the model packs as themselves (``Model.param_index``) are
    patched into copies of the base vector; any other is repacked row by row (it also enters
    derived quantities, e.g. the wheelset's W and G)."""
    model = params.model
    n = len(next(iter(columns.values())))
    direct = all(k in model.param_index for k in columns)
    if direct:
        P = np.tile(model.pack(params), (n, 1))
        for k, vals in columns.items():
            P[:, model.param_index[k]] = vals
        return P
    return np.array([model.pack(params.replace(**{k: float(v[i]) for k, v in columns.items()})) for i in range(n)])


__all__ = ["linear_matrix", "spectral_abscissa", "eigen", "followed_mode", "least_damped", "undamped_everywhere",
           "UNDAMPED_ZETA", "critical_speed", "calibrate",
           "compare_variants", "critical_speed_map", "packed_grid", "EigenResult", "CriticalSpeedResult",
           "CalibrationResult", "CriticalSpeedMap", "VMIN_DEFAULT", "VMAX_DEFAULT", "N_GRID_DEFAULT", "XTOL_DEFAULT"]
