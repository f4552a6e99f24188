"""The periodic-orbit problem: which model, which parameter is continued, and the scales.

A :class:`CycleProblem` is the *what* of a continuation run (BifurcationKit's ``problem``): a
model's parameter set, the name of the continuation parameter (``"V"``, the speed, or any
parameter of the model such as ``"Kx"``) and the scales that make the unknowns (x0 [state
units], T [s], parameter) comparable in the arclength norm.

The unknowns of the shooting problem are z = (x0[0..d-1], T, lam): the initial state on the
Poincaré section x0[phase_index] = 0, the period, and the parameter.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, closest
from ..models.params import model_of


@dataclass(frozen=True, eq=False)
class CycleProblem:
    """A periodic-orbit continuation problem (build it with :func:`cycle_problem`).

    Parameters
    ----------
    params : parameter set of a model
        The model and its parameters at the start.
    param : str
        Continuation parameter: ``"V"`` (the speed [m/s]; for the reference systems the
        parameter they call mu or eps) or the name of a model parameter (SI value).
    speed : float
        Speed [m/s] held fixed when ``param`` is not ``"V"``; ignored otherwise.
    x_scale : ndarray
        Typical size of each state component (arclength and residual scaling).
    T_scale, lam_scale : float
        Typical period [s] and parameter step (same unit as the parameter).
    label : str
        Human name of the problem (for provenance and plots).
    flow : callable, optional
        The flow kernel of the shooting flows, ``flow(model, x0, T, V, p, rtol, atol, h0, hmax,
        max_steps, switching, variational)`` returning what the compiled ``integrator.flow``
        returns (an independent integrator to cross-check against, the flow of a smoothed
        model); None: the model's compiled engine. A field of the problem, not process-wide
        state, so that problems with different flows can run side by side (thread runner).
    """

    params: object
    param: str = "V"
    speed: float = float("nan")
    x_scale: np.ndarray = field(default_factory=lambda: np.ones(2))
    T_scale: float = 1.0
    lam_scale: float = 1.0
    label: str = ""
    flow: object = None

    def __post_init__(self):
        # what the shooting code reads on every flow is computed once (a model property lookup
        # by state name cost ~5 us, paid ~10 times per flow)
        model = self.params.model
        set_ = object.__setattr__
        set_(self, "_p0", model.pack(self.params))
        set_(self, "_model", model)
        set_(self, "_dim", model.dim)
        set_(self, "_phase", model.phase_index)
        set_(self, "_lateral", model.lateral_index)
        zs = np.concatenate([np.asarray(self.x_scale, float), [self.T_scale, self.lam_scale]])
        zs.flags.writeable = False
        set_(self, "_z_scale", zs)
        xs = np.asarray(self.x_scale, float)
        rs = np.concatenate([xs, [xs[self._phase]]])
        rs.flags.writeable = False
        set_(self, "_residual_scale", rs)
        set_(self, "_symmetry", model.symmetry_for(self.params, None if self.param == "V" else self.param))

    @property
    def model(self):
        return self._model

    @property
    def dim(self) -> int:
        return self._dim

    @property
    def phase_index(self) -> int:
        """Component k of the phase condition x0[k] = 0 (the velocity of the lateral channel: the
        cycle starts at an extremum of it)."""
        return self._phase

    @property
    def lateral_index(self) -> int:
        """The component that measures a cycle's amplitude (the model's lateral channel)."""
        return self._lateral

    @property
    def symmetry(self) -> tuple | None:
        """Diagonal of the model's reflection S for these parameters, or None (a vehicle in a
        curve, or a continuation in the curve radius or cant, has none)."""
        return self._symmetry

    @property
    def is_speed(self) -> bool:
        return self.param == "V"

    @property
    def z_scale(self) -> np.ndarray:
        """Scale of z = (x0, T, lam) used by the arclength norm (read-only)."""
        return self._z_scale

    @property
    def residual_scale(self) -> np.ndarray:
        """Scale of the d + 1 shooting equations: x_scale, and that of the phase component."""
        return self._residual_scale

    @property
    def p(self) -> np.ndarray:
        """Packed parameter vector at the start."""
        return self._p0

    def lam0(self) -> float:
        """Value of the continuation parameter at the start (nan for 'V')."""
        if self.is_speed:
            return float("nan")
        return float(getattr(self.params, self.param))

    def evaluate_at(self, lam: float) -> tuple[float, np.ndarray]:
        """(V, p) to hand to the kernels when the continuation parameter equals ``lam``."""
        if self.is_speed:
            return float(lam), self._p0
        index = self.model.param_index.get(self.param)
        if index is None:  # the parameter also enters derived quantities: repack
            return self.speed, self.model.pack(self.params.replace(**{self.param: float(lam)}))
        q = self._p0.copy()
        q[index] = lam
        return self.speed, q

    def vector_field(self, x, lam: float) -> np.ndarray:
        """f(x; lam) from the model's compiled kernels."""
        V, p = self.evaluate_at(lam)
        out = np.empty(self.dim)
        self.model.kernels.rhs(np.ascontiguousarray(x, dtype=np.float64), V, p, out)
        return out

    def jacobian(self, x, lam: float) -> np.ndarray:
        """df/dx at (x; lam) from the model's compiled kernels."""
        V, p = self.evaluate_at(lam)
        out = np.empty((self.dim, self.dim))
        self.model.kernels.jac(np.ascontiguousarray(x, dtype=np.float64), V, p, out)
        return out

    def equilibrium(self, lam: float) -> np.ndarray:
        """The equilibrium at ``lam`` (Newton from x = 0; exactly 0 for a model with f(0) = 0)."""
        ok, x = self.model.equilibrium_packed(*self.evaluate_at(lam))
        if not ok:
            raise ParameterError(f"model {self.model.name!r}: no equilibrium at {self.param} = {lam:g}")
        return x

    # --- grazing of the switching surfaces ------------------------------------------------------
    def grazing_surfaces(self) -> list[tuple[int, int, float, float]]:
        """(surface index, slot in the tracked components, offset c_k, side of the equilibrium)
        of every surface that the model marks for grazing detection."""
        model = self.model
        out = []
        if not any(s.grazing for s in model.surfaces):
            return out
        offsets = model.surface_offsets(self.params)
        track = list(model.tracked)
        for k, s in enumerate(model.surfaces):
            if s.grazing:
                c = float(offsets[k])
                side = float(np.sign(-c)) or -1.0  # the side of x = 0: sign of g_k(0) = -c
                out.append((k, track.index(s.component), c, side))
        return out

    @property
    def grazing_level(self) -> float:
        """The lateral offset of the first grazing surface of the lateral channel (the flange
        clearance delta of the survey wheelset) [m]; nan when there is none."""
        return self.model.grazing_level(self.params)

    def grazing_test(self, tail: np.ndarray) -> float:
        """Test function of grazing from the extremes ``tail`` (tracked component x [max, min]) of
        a cycle: the largest overlap with a grazing surface (> 0 past the first contact)."""
        return self.nearest_flange(tail)[0]

    def nearest_flange(self, tail: np.ndarray) -> tuple[float, str]:
        """(the grazing test, name of the surface that attains it; nan, "" without such surfaces)."""
        tests = [(tail[j, 0] - c if side < 0 else c - tail[j, 1], k) for k, j, c, side in self._grazing]
        if not tests:
            return float("nan"), ""
        g, k = max(tests)
        return g, self.model.surfaces[k].name

    @property
    def _grazing(self):
        g = self.__dict__.get("_grazing_cache")
        if g is None:
            g = self.grazing_surfaces()
            object.__setattr__(self, "_grazing_cache", g)
        return g

    def __getstate__(self):
        # the compiled engine cached by the shooting flows is rebuilt on first use after unpickling
        state = dict(self.__dict__)
        state.pop("_engine", None)
        return state

    def with_params(self, params) -> "CycleProblem":
        return dataclasses.replace(self, params=params)

    def with_packed(self, p) -> "CycleProblem":
        """The same problem with the packed parameter vector ``p`` instead of its own (a finite-
        difference neighbour in a model parameter, for sensitivities): only the kernels see it."""
        q = copy.copy(self)
        object.__setattr__(q, "_p0", np.ascontiguousarray(p, dtype=np.float64))
        return q

    def with_flow(self, flow) -> "CycleProblem":
        """The same problem with the flow kernel ``flow`` (see ``flow``; None: the compiled one)."""
        return dataclasses.replace(self, flow=flow)


def cycle_problem(params, param: str = "V", *, speed: float | None = None) -> CycleProblem:
    """The periodic-orbit problem of the model of ``params``, continued in ``param``.

    Parameters
    ----------
    params : parameter set of a model
    param : str
        ``"V"`` (speed, m/s) or a parameter name of the model (e.g. ``"Kx"``, ``"conicity"``).
    speed : float, optional
        Fixed speed [m/s]; required when ``param`` is not ``"V"``.

    Raises
    ------
    ParameterError
        Unknown parameter name (with the closest allowed name) or a missing/invalid speed.
    """
    model = model_of(params)
    names = model.parameter_names
    allowed = ("V",) + names
    if param not in allowed:
        raise ParameterError(f"param={param!r} is not a continuation parameter{closest(param, allowed)}; "
                             f"allowed: V (speed) or one of {', '.join(names)}")
    if param != "V":
        if speed is None:
            raise ParameterError(f"param={param!r} needs a fixed speed (speed=... m/s)")
        speed = model.check_speed(speed)
        spec = next(p for p in model.parameters if p.name == param)
        if spec.optional and getattr(params, param) is None:
            raise ParameterError(f"param={param!r} is not set in these parameters; give it a value first")
    x_scale, T_scale = model.x_scale(params)
    lam_scale = 10.0 if param == "V" else max(abs(float(getattr(params, param))), 1e-12) * 0.2
    if not model.speed_positive and param == "V":
        lam_scale = 0.2
    return CycleProblem(params, param, float(speed) if speed else float("nan"), x_scale, T_scale, lam_scale,
                        params.source or model.name)


__all__ = ["CycleProblem", "cycle_problem"]
