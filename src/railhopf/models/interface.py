"""The model descriptor: everything an engine needs to know about a system, in one object.

A :class:`Model` plays the role of AUTO-07p's user file or BifurcationKit's problem: compiled
kernels with fixed signatures (``railhopf.models.kernels``) plus the names, units and meaning
that the engines need to report results. Engines never import a model's module; they read
this descriptor, reached from a parameter object as ``params.model``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
from numba.core.types.function_type import WrapperAddressProtocol
from numba.experimental.function_type import _get_wrapper_address

from ..errors import ConfigError, ParameterError
from . import kernels as KS
from .checks import check_derivatives as _check_derivatives
from .owner import model_of

POSITION, VELOCITY, OTHER = "position", "velocity", "other"
RULES = ("positive", "nonnegative", "real")


@dataclass(frozen=True)
class State:
    """One state variable: name, SI unit, kind, description, divergence limit and typical size.

    ``kind`` is ``"position"`` (a displacement or angle), ``"velocity"`` (its time derivative)
    or ``"other"`` (e.g. a first-order spin perturbation). A run whose |x| exceeds ``limit``
    ends as diverged; ``scale`` is the size of this component in a typical hunting cycle (it
    weighs the arclength norm of continuation). ``domain`` says that ``limit`` is also where the
    model ends (a wheelset at the end of its contact table), so that no root of f beyond it is
    taken for an equilibrium; other limits only guard a simulation against divergence (a car
    body's quasi-static offset in a curve may exceed one).
    """

    name: str
    unit: str
    kind: str = OTHER
    description: str = ""
    limit: float = math.inf
    scale: float = 1.0
    domain: bool = False

    @property
    def label(self) -> str:
        """``name [unit]``, the form used in tables and figure axes."""
        return f"{self.name} [{self.unit}]"


@dataclass(frozen=True)
class Parameter:
    """One physical parameter: name, SI unit, rule ('positive', 'nonnegative' or 'real'),
    one-line description, default (None: required) and whether None is a valid value."""

    name: str
    unit: str
    rule: str = "real"
    description: str = ""
    default: float | None = None
    optional: bool = False


@dataclass(frozen=True)
class Surface:
    """A switching surface g_k(x) = x[component] - c_k = 0 where the vector field has a kink.

    The integrator locates every crossing and restarts its step there; continuation reports the
    grazing of a periodic orbit with the surfaces that have ``grazing=True`` (e.g. the flange
    contact, not the sign change of a damper velocity, which every cycle crosses).
    """

    name: str
    component: int
    description: str = ""
    grazing: bool = False


class FunctionPointer(WrapperAddressProtocol):
    """A compiled kernel as a first-class function value of a fixed numba type.

    Passing the dispatcher itself would make it part of the callee's cache key (a new entry per
    process); the address of its C wrapper, typed by the contract signature, keeps one cached
    engine for every model.
    """

    def __init__(self, dispatcher, sig):
        self.dispatcher = dispatcher
        self._sig = sig
        self._addr = _get_wrapper_address(dispatcher, sig)

    def __wrapper_address__(self):
        return self._addr

    def signature(self):
        return self._sig


@dataclass(frozen=True, eq=False)
class Kernels:
    """The compiled functions of a model (see ``railhopf.models.kernels`` for the contract)."""

    rhs: object
    jac: object
    dfdV: object
    switch_values: object = KS.no_switches


def check_parameter_value(spec: Parameter, val) -> float:
    """Validate one value against its spec; the error names it, its unit and what is allowed."""
    name, unit, desc = spec.name, spec.unit, spec.description or spec.name
    if isinstance(val, bool) or isinstance(val, str) or not hasattr(val, "__float__"):
        raise ParameterError(f"{name}={val!r} is not a number; {name} ({desc}) is a real number in {unit}")
    try:
        x = float(val)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={val!r} is not a number; {name} ({desc}) is a real number in {unit}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name}={x} is not finite; {name} ({desc}) must be a finite number in {unit}")
    if spec.rule == "positive" and not x > 0:
        raise ParameterError(f"{name}={x:g} is not allowed: {name} ({desc}) must be > 0 {unit}")
    if spec.rule == "nonnegative" and not x >= 0:
        raise ParameterError(f"{name}={x:g} is not allowed: {name} ({desc}) must be >= 0 {unit}")
    return x


def _checked_pack(pack, model_name: str, probe=None):
    """``pack`` as the kernels need it: a C-contiguous 1-D float64 array. A list or tuple of
    numbers is converted (a plain ndarray passes untouched); anything else is a clear error here
    instead of a numba type error at the first engine call. ``probe(p)`` runs on the first
    packed vector (the kernels' check, ``Model._probe_kernels``)."""
    if getattr(pack, "_railhopf_checked", False) or not callable(pack):
        return pack
    pending = [probe] if probe is not None else []

    def checked(params):
        v = _as_vector(pack(params))
        if pending:
            pending[0](v)  # raises on a faulty kernel, and then checks again next time
            pending.clear()
        return v

    def _as_vector(v):
        if type(v) is np.ndarray and v.dtype == np.float64 and v.ndim == 1 and v.flags.c_contiguous:
            return v
        try:
            a = np.ascontiguousarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(f"model {model_name!r}: pack(params) returned {type(v).__name__} {str(v)[:60]!r}, "
                              "not numbers; it must return a 1-D array of floats (the vector the kernels read)") from None
        if a.ndim != 1:
            raise ConfigError(f"model {model_name!r}: pack(params) returned an array of shape {a.shape}; it must "
                              "return a 1-D array of floats (the vector the kernels read)")
        return a

    checked._railhopf_checked = True
    checked.__wrapped__ = pack
    return checked


#: speed [m/s] at which a model's kernels are first probed (any V > 0 is allowed by every model)
PROBE_SPEED_MS = 10.0
#: two output fills, so that an entry a kernel never writes is told from one it writes
_SENTINELS = (1.2345678e300, -8.765432e299)


def _default_phase(states, lateral: str) -> str:
    """The phase state a model gets when it names none (see ``Model.phase``)."""
    names = [s.name for s in states]
    for cand in (lateral + "d", lateral + "_dot", lateral + "dot"):
        if cand in names:
            return cand
    i = names.index(lateral) if lateral in names else 0
    after = [s.name for s in states[i + 1:] if s.kind == "velocity"]
    if after:
        return after[0]
    return names[min(i + 1, len(names) - 1)]


@dataclass(frozen=True, eq=False)
class Model:
    """A dynamical system of the form dx/dt = f(x; V, p) that every engine can run.

    Parameters
    ----------
    name : str
        Registry name (``--model NAME``), e.g. ``"survey-wheelset"``.
    description : str
        One line for ``railhopf models``.
    states : tuple of State
        The state vector, in order.
    parameters : tuple of Parameter
        The physical parameters (SI).
    kernels : Kernels
        The compiled rhs, jac, dfdV and switch_values.
    pack : callable
        ``pack(params) -> float64 array``: the parameter vector the kernels read.
    surfaces : tuple of Surface
        Switching surfaces, in the order of ``kernels.switch_values``.
    lateral : str
        The state that measures hunting (max |y| of the leading wheelset): steady amplitude,
        Poincaré section (maxima of it), sweep's hunting test, continuation's amplitude.
    phase : str
        The state fixed to 0 by continuation's phase condition, so that a cycle starts at an
        extremum of ``lateral``. Default, from the state kinds: the velocity state named after
        ``lateral`` (``y`` -> ``yd``, ``y_dot``, ``ws1.y`` -> ``ws1.yd``), else the first state of
        kind ``"velocity"`` after it, else (a first-order system without velocity states) the
        state after ``lateral``.
    yaw : str or None
        A second channel whose extremes are tracked (yaw angle); None for none.
    variants : tuple of str
        Model variants (the first is the default).
    make_params : callable or None
        ``make_params(values, variant, source, provenance) -> params``; None gives a generic
        :class:`~railhopf.models.params.ModelParams`.
    validate : callable or None
        ``validate(params)``: model-level checks beyond each parameter's rule (raise
        ParameterError, or warn).
    derived : callable or None
        ``derived(params) -> dict`` of derived quantities with units in the keys (for display).
    presets : mapping
        Preset name -> TOML text (the same format as ``--config`` files).
    default_preset : str or None
    param_index : mapping
        Parameter name -> index in the packed vector, for parameters that enter it directly (a
        continuation or grid in such a parameter patches one entry instead of repacking).
    speed_positive : bool
        The model needs V > 0 (creep forces scale with 1/V).
    zero_equilibrium : bool
        x = 0 is the equilibrium at every speed (f(0; V) = 0: a vehicle on straight track); the
        linear analysis then uses it without Newton's method.
    symmetry : tuple of float or None
        Diagonal of a reflection S with f(S x) = S f(x) (the y -> -y symmetry of straight track).
    symmetry_breakers : tuple of str
        Parameters that break ``symmetry`` unless they are zero (a vehicle: ``curve_radius`` and
        ``cant``); :meth:`symmetry_for` gives the symmetry of a parameter set.
    scales : callable or None
        ``scales(params) -> (x_scale, period_s)`` of a typical hunting cycle; None: each
        state's ``scale`` and 1 s.
    capabilities : frozenset of str
        Optional analyses this model supports (e.g. ``"averaging"``).
    engine : str
        ``"generic"`` (one shared compiled engine; kernels called through function pointers) or
        ``"specialised"`` (an engine compiled for this model, its kernels inlined: ~20-30 % faster on
        linear analysis and continuation of a small model, one compile of ~30-60 s per machine;
        see ``railhopf.compiled.engines``).
    origin : str or None
        ``"package.module:ATTRIBUTE"`` from which a worker process re-imports the model.
    continuation_defaults : mapping
        Fields of ``ContinuationOptions`` that differ for this model when no options are given
        (a vehicle: looser integrator tolerances and longer steps).
    simulation_start : float or None
        Where ``railhopf continue`` starts when no start is given: None from the Hopf point; a
        number f from the cycle simulated at f times the linear critical speed, followed both
        ways and each way only to its first fold (a vehicle: 0.92, on its large hunting cycle).
    """

    name: str
    description: str
    states: tuple
    parameters: tuple
    kernels: Kernels
    pack: Callable
    surfaces: tuple = ()
    lateral: str = ""
    phase: str = ""
    yaw: str | None = None
    variants: tuple = ("default",)
    make_params: Callable | None = None
    validate: Callable | None = None
    derived: Callable | None = None
    presets: Mapping[str, str] = field(default_factory=dict)
    default_preset: str | None = None
    param_index: Mapping[str, int] = field(default_factory=dict)
    speed_positive: bool = True
    zero_equilibrium: bool = False
    symmetry: tuple | None = None
    symmetry_breakers: tuple = ()
    scales: Callable | None = None
    capabilities: frozenset = frozenset()
    engine: str = "generic"
    origin: str | None = None
    continuation_defaults: Mapping[str, float] = field(default_factory=dict)
    simulation_start: float | None = None

    def __post_init__(self):
        if not self.states:
            raise ConfigError(f"model {self.name!r}: states is empty")
        names = [s.name for s in self.states]
        if len(set(names)) != len(names):
            raise ConfigError(f"model {self.name!r}: state names repeat: {names}")
        pnames = [p.name for p in self.parameters]
        if len(set(pnames)) != len(pnames):
            raise ConfigError(f"model {self.name!r}: parameter names repeat: {pnames}")
        for p in self.parameters:
            if p.rule not in RULES:
                raise ConfigError(f"model {self.name!r}: parameter {p.name!r} has rule {p.rule!r}; allowed: "
                                  f"{', '.join(RULES)}")
        for s in self.surfaces:
            if not 0 <= s.component < len(self.states):
                raise ConfigError(f"model {self.name!r}: surface {s.name!r} has component {s.component}, "
                                  f"outside 0..{len(self.states) - 1}")
        lateral = self.lateral or names[0]
        phase = self.phase or _default_phase(self.states, lateral)
        for role, st in (("lateral", lateral), ("phase", phase), ("yaw", self.yaw)):
            if st is not None and st not in names:
                raise ConfigError(f"model {self.name!r}: {role}={st!r} is not a state; states: {', '.join(names)}")
        object.__setattr__(self, "lateral", lateral)
        object.__setattr__(self, "phase", phase)
        if self.symmetry is not None and len(self.symmetry) != len(names):
            raise ConfigError(f"model {self.name!r}: symmetry has {len(self.symmetry)} entries for {len(names)} states")
        if self.engine not in ("generic", "specialised"):
            raise ConfigError(f"model {self.name!r}: engine={self.engine!r}; allowed: 'generic' or 'specialised'")
        if self.default_preset is not None and self.default_preset not in self.presets:
            raise ConfigError(f"model {self.name!r}: default_preset {self.default_preset!r} is not among its presets")
        k = self.kernels
        compiled = Kernels(
            KS.compile_kernel(k.rhs, KS.RHS_SIG, "rhs", self.name),
            KS.compile_kernel(k.jac, KS.JAC_SIG, "jac", self.name),
            KS.compile_kernel(k.dfdV, KS.DFDV_SIG, "dfdV", self.name),
            KS.compile_kernel(k.switch_values, KS.SWITCH_SIG, "switch_values", self.name),
        )
        object.__setattr__(self, "kernels", compiled)
        object.__setattr__(self, "pack", _checked_pack(self.pack, self.name, self._probe_kernels))
        object.__setattr__(self, "_pointers", None)

    def _probe_kernels(self, p: np.ndarray) -> None:
        """Call every kernel once, on the first parameter vector packed, at a test state (1 % of
        each state's typical size, V = PROBE_SPEED_MS), with the outputs filled with two
        different sentinels: an entry the kernel never writes, or a non-finite value, is a
        ``ConfigError`` naming the kernel, the entry and its state, instead of garbage deep
        inside an engine. (Writes beyond the outputs cannot be seen: a kernel may legitimately
        fill its whole ``out``, so the buffers have exactly the model's size.)"""
        d = self.dim
        x = np.array([0.01 * (s.scale if math.isfinite(s.scale) and s.scale > 0 else 1.0) for s in self.states])
        V = PROBE_SPEED_MS
        names = self.state_names
        surf = tuple(s.name for s in self.surfaces)
        k = self.kernels
        checks = (("rhs", lambda o: k.rhs(x, V, p, o), (d,), (names,)),
                  ("jac", lambda o: k.jac(x, V, p, o), (d, d), (names, names)),
                  ("dfdV", lambda o: k.dfdV(x, V, p, o), (d,), (names,)),
                  ("switch_values", lambda o: k.switch_values(x, p, o), (len(surf),), (surf,)))
        for role, call, shape, labels in checks:
            runs = []
            for sentinel in _SENTINELS:
                out = np.full(shape, sentinel)
                try:
                    call(out)
                except Exception as exc:  # a kernel must not raise: say which one did, and where
                    raise ConfigError(f"model {self.name!r}: {role} raised {type(exc).__name__} ({exc}) at the test "
                                      f"state x = 0.01 x each state's scale, V = {V:g} m/s; kernels must not raise "
                                      "(compile them with error_model='numpy')") from None
                runs.append(out)
            unset = (runs[0] == _SENTINELS[0]) & (runs[1] == _SENTINELS[1])
            bad = unset | ~np.isfinite(runs[0])
            if np.any(bad):
                idx = tuple(int(i) for i in np.argwhere(bad)[0])
                label = " / ".join(lab[i] for lab, i in zip(labels, idx))
                what = "never writes" if unset[idx] else f"gives {float(runs[0][idx])} for"
                raise ConfigError(f"model {self.name!r}: {role} {what} out{list(idx)} ({label}) at the test state "
                                  f"x = 0.01 x each state's scale, V = {V:g} m/s; every entry must be a finite "
                                  "number (check the kernel's loops and the packed parameters)")

    # --- shapes and indices ------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return len(self.states)

    @property
    def state_names(self) -> tuple:
        return tuple(s.name for s in self.states)

    @property
    def parameter_names(self) -> tuple:
        return tuple(p.name for p in self.parameters)

    @property
    def valued_parameters(self) -> tuple:
        """Parameters that always hold a number (not optional): the ones a study, map,
        calibration or continuation can vary."""
        return tuple(p.name for p in self.parameters if not p.optional)

    @property
    def n_surfaces(self) -> int:
        return len(self.surfaces)

    def state_index(self, name: str) -> int:
        from ..errors import closest

        try:
            return self.state_names.index(name)
        except ValueError:
            raise ParameterError(f"{name!r} is not a state of model {self.name!r}{closest(name, self.state_names)}; "
                                 f"states: {', '.join(self.state_names)}") from None

    @property
    def lateral_index(self) -> int:
        return self.state_index(self.lateral)

    @property
    def phase_index(self) -> int:
        return self.state_index(self.phase)

    @property
    def yaw_index(self) -> int:
        return -1 if self.yaw is None else self.state_index(self.yaw)

    def _cached(self, key, make):
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            cache[key] = make()
        return cache[key]

    @property
    def surface_components(self) -> np.ndarray:
        """Component of each surface (one dummy entry when there is none: numba needs an array)."""
        return self._cached("swc", lambda: np.array([s.component for s in self.surfaces] or [0], dtype=np.int64))

    @property
    def tracked(self) -> np.ndarray:
        """Components whose extrema the integrator locates: lateral, yaw, and every component of
        a grazing surface (their extremes decide grazing)."""
        def make():
            comps = [self.lateral_index]
            if self.yaw is not None:
                comps.append(self.yaw_index)
            for s in self.surfaces:
                if s.grazing and s.component not in comps:
                    comps.append(s.component)
            return np.array(comps, dtype=np.int64)

        return self._cached("tracked", make)

    def domain_limits(self) -> np.ndarray:
        """|x_i| beyond which the model is not defined, per state (inf where it is everywhere):
        the ``limit`` of the states marked ``domain``."""
        return self._cached("domain_limits", lambda: np.array(
            [s.limit if s.domain else math.inf for s in self.states], dtype=float))

    def limits(self, overrides: Mapping[str, float] | None = None) -> np.ndarray:
        """Divergence limits |x_i| per state, with ``overrides`` by state name."""
        lim = self._cached("limits", lambda: np.array([s.limit for s in self.states], dtype=float))
        if not overrides:
            return lim
        lim = lim.copy()
        for k, v in overrides.items():
            lim[self.state_index(k)] = float(v)
        return lim

    @property
    def pointers(self) -> tuple:
        """(rhs, jac, dfdV, switch_values) as function values for the compiled engines."""
        if self._pointers is None:
            k = self.kernels
            object.__setattr__(self, "_pointers", (
                FunctionPointer(k.rhs, KS.RHS_SIG), FunctionPointer(k.jac, KS.JAC_SIG),
                FunctionPointer(k.dfdV, KS.DFDV_SIG), FunctionPointer(k.switch_values, KS.SWITCH_SIG)))
        return self._pointers

    # --- evaluation (checked, Python level) --------------------------------------------------
    def check_state(self, x, name: str = "x0") -> np.ndarray:
        """A state vector of this model as a float array; the error names it and the states."""
        try:
            v = np.asarray(x, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}={x!r} is not a list of numbers; the state of {self.name} is "
                                 f"({', '.join(s.label for s in self.states)})") from None
        if v.shape != (self.dim,):
            raise ParameterError(f"{name} has {v.size} entries; the state of {self.name} has {self.dim}: "
                                 f"({', '.join(s.label for s in self.states)})")
        if not np.all(np.isfinite(v)):
            raise ParameterError(f"{name}={v.tolist()!r} has non-finite entries; every state must be a finite number")
        return v

    def check_speed(self, speed, name: str = "speed") -> float:
        """Validate the bifurcation parameter V: finite, and > 0 [m/s] when the model needs it."""
        try:
            v = float(speed)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}={speed!r} is not a number; a speed is a number > 0 m/s") from None
        if not math.isfinite(v) or (self.speed_positive and v <= 0.0):
            need = "finite and > 0 m/s" if self.speed_positive else "finite"
            raise ParameterError(f"{name}={speed!r} is not allowed: a speed must be {need}")
        return v

    def rhs(self, params, speed: float, x) -> np.ndarray:
        out = np.empty(self.dim)
        self.kernels.rhs(self.check_state(x, "x"), self.check_speed(speed), self.pack(params), out)
        return out

    def jacobian(self, params, speed: float, x=None) -> np.ndarray:
        """df/dx at x (default: the equilibrium at this speed)."""
        V = self.check_speed(speed)
        x = self.equilibrium_state(params, V) if x is None else self.check_state(x, "x")
        out = np.empty((self.dim, self.dim))
        self.kernels.jac(np.ascontiguousarray(x, dtype=float), V, self.pack(params), out)
        return out

    def dfdV(self, params, speed: float, x) -> np.ndarray:
        out = np.empty(self.dim)
        self.kernels.dfdV(self.check_state(x, "x"), self.check_speed(speed), self.pack(params), out)
        return out

    def check_derivatives(self, params, speed: float, x=None, **kw):
        """``jac`` and ``dfdV`` against central differences of ``rhs``
        (:func:`railhopf.models.checks.check_derivatives`): a DerivativeCheck whose status says
        whether they agree and, if not, which entry is wrong."""
        if model_of(params) is not self:
            raise ParameterError(f"params are of model {model_of(params).name!r}, not {self.name!r}")
        return _check_derivatives(params, speed, x, **kw)

    def switch_values(self, params, x) -> np.ndarray:
        out = np.empty(max(self.n_surfaces, 1))
        self.kernels.switch_values(self.check_state(x, "x"), self.pack(params), out)
        return out[: self.n_surfaces]

    def equilibrium_state(self, params, speed: float) -> np.ndarray:
        """The equilibrium f(x; V) = 0 at ``speed`` by Newton's method from x = 0 (x = 0 exactly for a
        model with f(0) = 0, such as a vehicle on straight track).

        Raises ParameterError when Newton does not converge: no equilibrium, no linear analysis.
        """
        V = float(speed)
        ok, x = self.equilibrium_packed(V, self.pack(params))
        if not ok:
            raise ParameterError(f"model {self.name!r}: no equilibrium found at V = {V:g} m/s (Newton from x = 0 "
                                 "did not converge)")
        return x

    def equilibrium_packed(self, V: float, p: np.ndarray) -> tuple[bool, np.ndarray]:
        """(converged, x) of the equilibrium at speed V for the packed parameters p (the compiled
        Newton of the model's linear engine; x = 0 directly when ``zero_equilibrium``)."""
        from ..compiled.engines import engine

        eng = engine(self)
        return eng.linear.equilibrium_at(*eng.pointers[:2], self.zero_equilibrium, self.domain_limits(), self.dim,
                                         float(V), p)

    def surface_offsets(self, params) -> np.ndarray:
        """c_k of every surface, g_k(x) = x[component_k] - c_k (from g at x = 0, exactly)."""
        return -self.switch_values(params, np.zeros(self.dim))

    def grazing_level(self, params) -> float:
        """Offset of the nearest grazing surface of the lateral channel on its positive side (the
        flange clearance delta of the survey wheelset) [m]; nan when there is none."""
        c = self.surface_offsets(params)
        levels = [float(c[k]) for k, s in enumerate(self.surfaces)
                  if s.grazing and s.component == self.lateral_index and c[k] > 0]
        return min(levels) if levels else float("nan")

    def lateral_state(self, value: float) -> np.ndarray:
        """The state with the lateral channel at ``value`` and every other state 0."""
        x = np.zeros(self.dim)
        x[self.lateral_index] = float(value)
        return x

    def symmetry_for(self, params, varied: str | None = None) -> tuple | None:
        """The reflection S of ``params`` (None when it has none): the model's ``symmetry``
        unless a symmetry-breaking parameter is nonzero or is the one ``varied``."""
        if self.symmetry is None:
            return None
        for name in self.symmetry_breakers:
            if name == varied or float(getattr(params, name)) != 0.0:
                return None
        # a description can be asymmetric in ways no flag tells (a one-sided link in a user's
        # vehicle): check f(S x) = S f(x) on a few states of the size of a cycle
        S = np.asarray(self.symmetry, float)
        p = self.pack(params)
        scale = np.array([s.scale for s in self.states], float)
        rng = np.random.default_rng(0)
        for _ in range(3):
            x = 0.5 * scale * rng.uniform(-1.0, 1.0, self.dim)
            f1, f2 = np.empty(self.dim), np.empty(self.dim)
            self.kernels.rhs(x, 20.0, p, f1)
            self.kernels.rhs(S * x, 20.0, p, f2)
            if not np.all(np.abs(f2 - S * f1) <= 1e-9 * (np.abs(f1) + 1e-9 / scale)):
                return None
        return self.symmetry

    def x_scale(self, params) -> tuple[np.ndarray, float]:
        if self.scales is not None:
            xs, T = self.scales(params)
            return np.asarray(xs, dtype=float), float(T)
        return np.array([s.scale for s in self.states], dtype=float), 1.0

    def to_dict(self) -> dict:
        return {
            "name": self.name, "description": self.description,
            "states": [{"name": s.name, "unit": s.unit, "kind": s.kind, "description": s.description}
                       for s in self.states],
            "parameters": [{"name": p.name, "unit": p.unit, "rule": p.rule, "description": p.description,
                            "default": p.default} for p in self.parameters],
            "surfaces": [{"name": s.name, "component": self.states[s.component].name, "description": s.description,
                          "grazing": s.grazing} for s in self.surfaces],
            "lateral": self.lateral, "variants": list(self.variants), "presets": sorted(self.presets),
            "default_preset": self.default_preset, "capabilities": sorted(self.capabilities),
        }

    def __repr__(self) -> str:
        return f"Model({self.name!r}, {self.dim} states, {len(self.parameters)} parameters)"


__all__ = ["State", "Parameter", "Surface", "Kernels", "Model", "FunctionPointer", "check_parameter_value",
           "POSITION", "VELOCITY", "OTHER"]
