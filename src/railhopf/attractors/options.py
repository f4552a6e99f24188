"""How the attractor search runs (:class:`AttractorOptions`) and where its starts come from
(:class:`Start`): disturbances measured in the model's own flange clearances."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, closest
from ..results import to_jsonable

START_KINDS = ("small", "flange", "asymmetric")
LYAPUNOV_METHODS = ("auto", "variational", "tangent", "off")


def _positive(owner: str, name: str, v, *, integer: bool = False, minimum=None) -> None:
    if integer:
        ok = isinstance(v, int) and not isinstance(v, bool) and v >= (1 if minimum is None else minimum)
        if not ok:
            raise ParameterError(f"{owner}.{name}={v!r} must be an integer >= {1 if minimum is None else minimum}")
        return
    if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
        raise ParameterError(f"{owner}.{name}={v!r} must be a finite number > 0")


@dataclass(frozen=True)
class Start:
    """One disturbance from which a hunting attractor is sought at the top speed.

    The state is the model's equilibrium plus a displacement of its *flange channels*: the
    lateral channel and every state that carries a grazing surface (each wheelset's y of a
    vehicle), in units of that channel's own flange clearance on the side it is moved to: the
    gap between the channel's equilibrium value and the nearest grazing surface on that side
    (the state's ``scale`` when it has none). On straight track the equilibrium is 0 and the
    clearance the flange offset; in a curve a wheelset sits off centre, nearer one flange.

    Attributes
    ----------
    kind : str
        'small' (the lateral channel alone at ``level``, default 0.1 clearance: it grows only
        where the equilibrium is unstable), 'flange' (every flange channel at +``level``,
        default 0.95: in phase, at the flange) or 'asymmetric' (every flange channel at a random
        level in [0.3, 1] ``level`` (default 0.95) with a random sign, the lateral channel
        positive: breaks the left-right and front-rear symmetry).
    level : float or None
        Size in clearances (None: the kind's default).
    seed : int
        Seed of the 'asymmetric' draw (numpy ``default_rng``); recorded in the result.
    """

    kind: str = "flange"
    level: float | None = None
    seed: int = 0

    def __post_init__(self):
        if self.kind not in START_KINDS:
            raise ParameterError(f"Start.kind={self.kind!r}{closest(str(self.kind), START_KINDS)}; allowed: "
                                 f"{', '.join(START_KINDS)}")
        if self.level is not None:
            _positive("Start", "level", self.level)
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ParameterError(f"Start.seed={self.seed!r} must be an integer >= 0")

    @classmethod
    def parse(cls, spec) -> "Start":
        """A Start from a Start, a kind name, or 'asymmetric:SEED'."""
        if isinstance(spec, Start):
            return spec
        if isinstance(spec, str):
            kind, _, seed = spec.partition(":")
            if seed:
                try:
                    return cls(kind.strip(), seed=int(seed))
                except ValueError:
                    raise ParameterError(f"start {spec!r}: the seed after ':' must be an integer >= 0") from None
            return cls(kind.strip())
        raise ParameterError(f"start {spec!r} must be a Start or one of {', '.join(START_KINDS)} "
                             "(optionally 'asymmetric:SEED')")

    @property
    def label(self) -> str:
        return f"{self.kind}:{self.seed}" if self.kind == "asymmetric" else self.kind

    def displacement(self, model, params, x_eq=None) -> np.ndarray:
        """The displacement from the equilibrium ``x_eq`` (None: x = 0) (one entry per state) [SI]."""
        channels, up, down = side_clearances(model, params, x_eq)
        dx = np.zeros(model.dim)
        lat = model.lateral_index
        if self.kind == "small":
            dx[lat] = (0.1 if self.level is None else self.level) * up[channels.index(lat)]
            return dx
        level = 0.95 if self.level is None else self.level
        if self.kind == "flange":
            for c, d in zip(channels, up):
                dx[c] = level * d
            return dx
        rng = np.random.default_rng(self.seed)
        for c, du, dd in zip(channels, up, down):
            size = rng.uniform(0.3, 1.0) * level
            sign = 1.0 if c == lat else (1.0 if rng.random() < 0.5 else -1.0)
            dx[c] = sign * size * (du if sign > 0 else dd)
        return dx

    def to_dict(self) -> dict:
        return {"kind": self.kind, "level": self.level, "seed": self.seed, "label": self.label}


DEFAULT_STARTS = (Start("small"), Start("flange"), Start("asymmetric", seed=1))


def flange_channels(model, params) -> tuple[list, list]:
    """(components, clearances [SI]) of the lateral channel and of every state with a grazing
    surface: the smallest positive offset of its grazing surfaces, the state's ``scale`` where it
    has none (a model without flanges)."""
    offsets = model.surface_offsets(params) if model.n_surfaces else np.zeros(0)
    comps = [model.lateral_index] + sorted({s.component for s in model.surfaces if s.grazing} - {model.lateral_index})
    out = []
    for c in comps:
        levels = [abs(float(offsets[k])) for k, s in enumerate(model.surfaces)
                  if s.grazing and s.component == c and abs(float(offsets[k])) > 0]
        scale = float(model.states[c].scale)
        out.append(min(levels) if levels else (scale if math.isfinite(scale) and scale > 0 else 1.0))
    return comps, out


def side_clearances(model, params, x_eq=None) -> tuple[list, list, list]:
    """(components, clearance upwards [m], clearance downwards [m]) of the flange channels from
    the equilibrium ``x_eq`` (None: x = 0): the gap to the nearest grazing surface above and below
    the channel's equilibrium value (the state's ``scale`` on a side without one)."""
    comps, sym = flange_channels(model, params)
    if x_eq is None:
        return comps, list(sym), list(sym)
    offsets = model.surface_offsets(params) if model.n_surfaces else np.zeros(0)
    up, down = [], []
    for c, fallback in zip(comps, sym):
        e = float(x_eq[c])
        levels = [float(offsets[k]) - e for k, s in enumerate(model.surfaces) if s.grazing and s.component == c]
        above = [g for g in levels if g > 0]
        below = [-g for g in levels if g < 0]
        scale = float(model.states[c].scale)
        free = scale if math.isfinite(scale) and scale > 0 else fallback
        up.append(min(above) if above else free)
        down.append(min(below) if below else free)
    return comps, up, down


@dataclass(frozen=True)
class AttractorOptions:
    """How each speed is tested and how the search is run. Change with ``dataclasses.replace``.

    Attributes
    ----------
    window_s : float
        Length of one envelope window of a refinement (persistence) test [s] (2.0: about ten
        hunting periods of the survey wheelset and of the Cooperrider vehicles at 4.7 Hz). A test's
        times are numbers of windows, so doubling ``window_s`` doubles every observation (the test
        of window independence) and leaves the path alone.
    path_window_s : float
        Window [s] of what carries the hunting down: the starts, the down-sweep and the ramps
        (2.0). Apart from ``window_s`` because where attractors coexist (the Cooperrider car below
        57 m/s) it decides which one the search carries down: changing it changes the path, as a
        start set does (docs/benchmarks.md, "Path dependence, measured").
    sweep_windows : int
        Windows a speed of the down-sweep runs at most before the envelope verdict (10). A sweep
        speed stops early when two successive windows agree to ``rtol`` (settled) or the motion
        has collapsed.
    observe_windows : int
        Windows of one refinement test (10 = 20 s). A refinement test is cut short when the
        motion collapses, or after half of them when the envelope shows no decrease at all;
        never as merely settled: near a fold the ghost of the lost cycle holds the envelope
        nearly still for a while, decaying slowly.
    start_windows : int
        Windows a start runs at most at the top speed (20): a small disturbance needs time to grow.
    max_extensions : int
        Times an undecided verdict (a decay neither collapsing nor levelling off) doubles the
        observation before the trend's sign decides (2).
    rtol : float
        Relative change of the envelope below which it counts as steady (1e-3).
    hunting_threshold_m : float
        Amplitude below which there is no hunting [m] (1e-4, as ``railhopf.sweep``).
    death_fraction : float
        The motion has collapsed when its envelope falls below this fraction of the envelope it
        started the test with (0.1) or below ``hunting_threshold_m``.
    step_fraction : float
        Speed step of the down-sweep as a fraction of the linear critical speed (0.04: 4.4 m/s
        on the Cooperrider car, 1.8 m/s on survey2012). A quarter of it is the longest jump
        after which a death is taken as it is (longer ones are tested again, see
        ``railhopf.attractors.search``).
    ramp_s : float
        Time [s] a refinement ramp takes to cross one sweep step (20: 0.22 m/s^2 on the car).
    ramp_rates : tuple of float
        Rates of the ramps each refined chain is carried down on, as multiples of
        step / ``ramp_s`` (1, 0.5): each ramp is a path refined on its own, and the lowest wins.
    vmax_factor, vmin_factor : float
        Default top and bottom speeds as multiples of the linear critical speed (1.05, 0.2).
    top_growth : float
        When vmax is not given and no start hunts at the default top speed, the top is raised by
        this factor (1.5) until one does, within the linear analysis's speed range; 1: not raised.
    poincare_rtol : float
        Spread of the Poincaré points below which a cycle is periodic (1e-3).
    lyapunov_time_s : float
        Averaging time [s] of the largest Lyapunov exponent of a non-periodic attractor (20;
        0: not computed, the attractor is reported 'non-periodic').
    lyapunov_max_states : int
        Models with at most this many states (8) get the exponent from the full variational
        flow (d + 1 times a simulation: cheap for the wheelset); with ``lyapunov_method``
        'auto', larger ones (a vehicle) from one tangent vector (about twice a simulation,
        ``railhopf.simulation.lyapunov``). Also the bound of a cheap model for ``fold_check``
        and for the default tolerances.
    lyapunov_method : str
        'auto' (above), 'variational', 'tangent' or 'off' (non-periodic attractors are reported
        'non-periodic').
    fold_check : str or bool
        'auto' (a model with at most ``lyapunov_max_states`` states whose lowest attractor is
        periodic), True or False: also compute the fold of cycles by continuation.
    integrator : IntegratorOptions or None
        Options of the simulations (None: DOP853 at rtol 1e-8, atol 1e-11 for at most 8 states;
        RK45 at rtol 1e-6, atol 1e-9 for a vehicle, DYTSI's relative tolerance). The tangent
        method of the Lyapunov exponent integrates with the same pair.
    """

    window_s: float = 2.0
    path_window_s: float = 2.0
    sweep_windows: int = 10
    observe_windows: int = 10
    start_windows: int = 20
    max_extensions: int = 2
    rtol: float = 1e-3
    hunting_threshold_m: float = 1e-4
    death_fraction: float = 0.1
    step_fraction: float = 0.04
    ramp_s: float = 20.0
    ramp_rates: tuple = (1.0, 0.5)
    vmax_factor: float = 1.05
    top_growth: float = 1.5
    vmin_factor: float = 0.2
    poincare_rtol: float = 1e-3
    lyapunov_time_s: float = 20.0
    lyapunov_max_states: int = 8
    lyapunov_method: str = "auto"
    fold_check: object = "auto"
    integrator: object = None

    def __post_init__(self):
        own = "AttractorOptions"
        for name in ("window_s", "path_window_s", "rtol", "hunting_threshold_m", "step_fraction", "vmax_factor", "vmin_factor",
                     "poincare_rtol", "ramp_s"):
            _positive(own, name, getattr(self, name))
        for name in ("sweep_windows", "start_windows"):
            _positive(own, name, getattr(self, name), integer=True, minimum=2)
        _positive(own, "observe_windows", self.observe_windows, integer=True, minimum=3)
        if not (isinstance(self.ramp_rates, tuple) and self.ramp_rates):
            raise ParameterError(f"{own}.ramp_rates={self.ramp_rates!r} must be a non-empty tuple of numbers > 0")
        for v in self.ramp_rates:
            _positive(own, "ramp_rates entry", v)
        _positive(own, "max_extensions", self.max_extensions, integer=True, minimum=0)
        _positive(own, "lyapunov_max_states", self.lyapunov_max_states, integer=True, minimum=0)
        if not (isinstance(self.death_fraction, (int, float)) and 0 < self.death_fraction < 1):
            raise ParameterError(f"{own}.death_fraction={self.death_fraction!r} must be in (0, 1)")
        if not (isinstance(self.lyapunov_time_s, (int, float)) and math.isfinite(self.lyapunov_time_s)
                and self.lyapunov_time_s >= 0):
            raise ParameterError(f"{own}.lyapunov_time_s={self.lyapunov_time_s!r} must be a finite number >= 0 (0: off)")
        if self.lyapunov_method not in LYAPUNOV_METHODS:
            raise ParameterError(f"{own}.lyapunov_method={self.lyapunov_method!r}"
                                 f"{closest(str(self.lyapunov_method), LYAPUNOV_METHODS)}; allowed: "
                                 f"{', '.join(LYAPUNOV_METHODS)}")
        if self.fold_check not in ("auto", True, False):
            raise ParameterError(f"{own}.fold_check={self.fold_check!r}; allowed: 'auto', True or False")
        if not (isinstance(self.top_growth, (int, float)) and not isinstance(self.top_growth, bool)
                and math.isfinite(self.top_growth) and self.top_growth >= 1.0):
            raise ParameterError(f"{own}.top_growth={self.top_growth!r} must be a finite number >= 1 (1: the top "
                                 "speed is not raised)")
        if self.vmin_factor >= self.vmax_factor:
            raise ParameterError(f"{own}.vmin_factor={self.vmin_factor!r} must be below vmax_factor={self.vmax_factor!r}")
        if self.integrator is not None:
            from ..simulation import IntegratorOptions

            if not isinstance(self.integrator, IntegratorOptions):
                raise ParameterError(f"{own}.integrator={self.integrator!r} must be a "
                                     "railhopf.simulation.IntegratorOptions or None")

    def lyapunov_for(self, model) -> str | None:
        """The method of ``railhopf.simulation.lyapunov_exponents`` for this model's non-periodic
        attractors (None: not computed)."""
        if self.lyapunov_time_s <= 0 or self.lyapunov_method == "off":
            return None
        if self.lyapunov_method == "auto":
            return "variational" if model.dim <= self.lyapunov_max_states else "tangent"
        return self.lyapunov_method

    def integrator_for(self, model):
        from ..simulation import IntegratorOptions

        if self.integrator is not None:
            return self.integrator
        # a vehicle's envelope is converged to 1e-3 between windows: rtol 1e-6 (DYTSI's) costs a
        # third of 1e-8 there. Its hunting steps are held short by the contact table's features,
        # not by accuracy: RK45 gives the car's envelope within 1.3e-6 of rtol 1e-10 (DOP853
        # within 1.4e-6) at 0.3-0.6 of DOP853's CPU (docs/integrator.md). The wheelset is cheap
        # at 1e-8 (the sweeps' tolerance)
        if model.dim <= self.lyapunov_max_states:
            return IntegratorOptions(rtol=1e-8, atol=1e-11)
        return IntegratorOptions(rtol=1e-6, atol=1e-9, method="RK45")

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "integrator"}
        integ = self.integrator
        d["integrator"] = to_jsonable(dataclasses.asdict(integ)) if dataclasses.is_dataclass(integ) else None
        return to_jsonable(d)


__all__ = ["AttractorOptions", "Start", "DEFAULT_STARTS", "START_KINDS", "flange_channels", "side_clearances"]
