"""Options of a continuation run (the *how*); a frozen dataclass, change it with dataclasses.replace."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError

#: special points detected by default (branch points only on a model that declares a symmetry)
DETECT_ALL = ("fold", "period_doubling", "neimark_sacker", "grazing", "branch_point")


@dataclass(frozen=True)
class ContinuationOptions:
    """Pseudo-arclength continuation of cycles.

    Arclength quantities are in scaled units (each unknown divided by ``problem.z_scale``: for the
    wheelset one unit is delta in y, 10 m/s in speed, 0.2 s in period).

    Attributes
    ----------
    ds, ds_min, ds_max : initial, smallest and largest arclength step (default 0.05, 1e-7, 0.4)
    max_points : cap on the number of cycles on the branch (default 400; MAX_STEPS status)
    target_iterations : Newton iterations aimed at by the step control (default 4)
    max_angle_rad : largest angle between consecutive tangents before the step is halved (0.3)
    newton_tol : scaled Newton update tolerance (1e-9)
    newton_max_iter : Newton iterations per corrector (8)
    trivial_tol : Floquet check of a corrected cycle: when its trivial multiplier is farther than
        this from 1, exact Newton iterations go on while their updates still contract (1e-7; the
        trivial multiplier is 1 only on the orbit itself, and near the grazing of a stiff contact
        the scaled tolerance ``newton_tol`` leaves it off by up to 1e-5, a false noise floor by
        1e-3; docs/continuation.md, "Stiff flanges")
    quasi_newton_restarts : times the quasi-Newton corrector restarts from the exact Jacobian of
        a variational check that did not confirm convergence, before exact Newton takes over
        (0; a vehicle, whose variational flow costs ~40 plain ones: 3)
    rtol, atol : integrator tolerances of the shooting flows (1e-10, 1e-12)
    start_amplitude : amplitude of the first cycle at a Hopf start, in units of the y scale (0.05)
    min_amplitude : stop when max|y| falls below this (y-scale units; default 0.5 * start)
    max_amplitude : stop when max|y| exceeds this (y-scale units; default 100)
    max_period_factor : stop when T exceeds this times the period scale (20; towards a homoclinic)
    max_multiplier : with shooting='single', stop when a Floquet multiplier exceeds this modulus
        (1e4): beyond it single shooting loses accuracy and the steps shrink; with 'auto' the
        cap is 1e12 where multiple shooting may take over (``po.Auto.multiplier_cap``)
    shooting : 'single' (default) or 'auto': with 'auto' the corrector switches from single to
        multiple shooting (``po.MultipleShooting``) on a cycle whose largest Floquet multiplier
        exceeds ``multiple_shooting_above``, with m = ceil(log10 |mu|_max) + 1 segments (each
        segment's monodromy then amplifies errors by at most ~10); ``CycleBranch.stats``
        reports 'single' or 'single+multiple'
    multiple_shooting_above : multiplier modulus above which 'auto' uses multiple shooting (1e3)
    max_folds : stop each run after the branch has turned in the parameter this many times
        (None: no limit). With 1, a run from a stable cycle ends just past the fold that is the
        nonlinear critical speed instead of following the unstable cycles beyond it
    bridge_grazing : when the branch from a Hopf point stops at a grazing point (a stiff contact
        turns it there within the integrator's resolution), go on from a cycle simulated on the
        far side and join the two parts (True)
    locate_tol : arclength tolerance of special-point location (1e-10)
    locate_max_iter : iterations of the Illinois/secant location (40)
    detect : kinds of special points to detect and locate
    symmetric : follow a spatio-temporally symmetric start cycle (x(t + T/2) = S x(t), the hunting
        of a vehicle on straight track) on the half-period equations S phi(T/2) - x0 = 0
        (the discretisation ``po.HalfPeriod``), whose solutions are the symmetric cycles only (False).
        A symmetry-breaking pitchfork is then a regular point: the branch goes through it, and
        the point is detected where a multiplier of the half-period map H = S dphi(T/2)/dx0
        crosses -1 (on the full-period equations the Jacobian is singular there, and the
        corrector can jump off the branch). The corrector is quasi-Newton on plain flows
        over T/2, checked by one variational flow over T/2 (the monodromy is H^2).
    transient_periods : simulated periods before the cycle is taken from a simulation start (300)
    """

    ds: float = 0.05
    ds_min: float = 1e-7
    ds_max: float = 0.4
    max_points: int = 400
    target_iterations: int = 4
    max_angle_rad: float = 0.3
    newton_tol: float = 1e-9
    newton_max_iter: int = 8
    trivial_tol: float = 1e-7
    quasi_newton_restarts: int = 0
    rtol: float = 1e-10
    atol: float = 1e-12
    start_amplitude: float = 0.05
    min_amplitude: float | None = None
    max_amplitude: float = 100.0
    max_period_factor: float = 20.0
    max_multiplier: float = 1e4
    shooting: str = "single"
    multiple_shooting_above: float = 1e3
    max_folds: int | None = None
    bridge_grazing: bool = True
    locate_tol: float = 1e-10
    locate_max_iter: int = 40
    detect: tuple = DETECT_ALL
    transient_periods: float = 300.0
    symmetric: bool = False

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max", "rtol", "atol", "start_amplitude", "max_amplitude", "newton_tol",
                     "trivial_tol", "locate_tol", "max_angle_rad", "max_period_factor", "transient_periods", "max_multiplier"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0):
                raise ParameterError(f"ContinuationOptions.{name}={v!r} must be a number > 0")
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ParameterError(f"need ds_min <= ds <= ds_max, got {self.ds_min}, {self.ds}, {self.ds_max}")
        for name in ("max_points", "target_iterations", "newton_max_iter", "locate_max_iter"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ParameterError(f"ContinuationOptions.{name}={v!r} must be an integer >= 1")
        if not (isinstance(self.quasi_newton_restarts, int) and self.quasi_newton_restarts >= 0):
            raise ParameterError(f"ContinuationOptions.quasi_newton_restarts={self.quasi_newton_restarts!r} must be "
                                 "an integer >= 0")
        if not isinstance(self.symmetric, bool):
            raise ParameterError(f"ContinuationOptions.symmetric={self.symmetric!r} must be True or False")
        if not isinstance(self.bridge_grazing, bool):
            raise ParameterError(f"ContinuationOptions.bridge_grazing={self.bridge_grazing!r} must be True or False")
        if self.max_folds is not None and not (isinstance(self.max_folds, int) and self.max_folds >= 1):
            raise ParameterError(f"ContinuationOptions.max_folds={self.max_folds!r} must be None or an integer >= 1")
        if self.shooting not in ("auto", "single"):
            raise ParameterError(f"ContinuationOptions.shooting={self.shooting!r}; allowed: 'auto' or 'single'")
        unknown = [k for k in self.detect if k not in DETECT_ALL]
        if unknown:
            raise ParameterError(f"ContinuationOptions.detect has unknown kinds {unknown}; allowed: {DETECT_ALL}")

    @property
    def amplitude_floor(self) -> float:
        return 0.5 * self.start_amplitude if self.min_amplitude is None else self.min_amplitude


__all__ = [
    "DETECT_ALL", "ContinuationOptions",
]
