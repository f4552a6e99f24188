"""Exact local sensitivities of the critical speeds, for any model.

Linear critical speed Vc (Hopf point of the equilibrium)
--------------------------------------------------------
At Vc the critical eigenvalue lambda of A(V, p) = df/dx at the equilibrium has Re lambda = 0.
With right and left eigenvectors v, w (A v = lambda v, w^H A = lambda w^H) first-order
perturbation theory gives d lambda / ds = w^H (dA/ds) v / (w^H v), and the implicit function
theorem on Re lambda(Vc(p), p) = 0 gives

    dVc/dp = - Re(d lambda / dp) / Re(d lambda / dV).

dA/dp and dA/dV are central differences of the compiled Jacobian (the kernels give no parameter
derivative). A is smooth in p and V (for the wheelset, linear in most parameters), so a central
difference with relative step h has truncation error ~h^2 |A'''| / 6 and rounding error
~eps |A| / h; h = eps^(1/3) ~ 6e-6 balances them at ~eps^(2/3) ~ 4e-11 relative. A parameter
that the model packs as itself (``Model.param_index``) is perturbed in the packed vector;
any other is repacked through ``params.replace`` (it also enters derived quantities).

Nonlinear critical speed V_nl (fold of cycles)
----------------------------------------------
The single-shooting system F(x0, T, V; p) = [phi(T; x0, V, p) - x0 ; x0[k]] = 0 has d + 1
equations in d + 2 unknowns. At a fold in V the (d+1) x (d+1) block dF/d(x0, T) is singular;
with its left null vector psi, the first-order variation of F along the branch gives

    dV_nl/dp = - psi . dF/dp / psi . dF/dV,

dF/dV from the variational equation (``railhopf.continuation.shooting.evaluate``), dF/dp from a
central difference of two flows integrated at rtol 1e-12. No single step serves every
parameter: the survey wheelset's fold lies only ~3e-7 m past flange contact, the flow depends
on delta, Kx, ... through the contact time, ~sqrt(penetration), and a step of 1e-5 delta
(~1e-7 m) is already outside the linear range (0.3 % error in dV_nl/d delta), while Kr enters
so weakly that a step of 1e-7 Kr drowns in the integrator's noise (0.4 % error). So the
relative steps 1e-4 .. 1e-7 are tried (8 flows per parameter) and the value of the step that
agrees best with the next larger one is taken (the plateau between truncation and noise);
``stats["rel_steps"]`` says which. When V_nl is the Hopf
point (a supercritical Hopf: no fold below it) dV_nl/dp = dVc/dp.

Elasticities are d ln V / d ln p = (dV/dp) p / V (0 for a parameter whose value is 0).

References: Seyranian & Mailybaev, *Multiparameter Stability Theory with Mechanical
Applications* (2003), Ch. 2; Kuznetsov, *Elements of Applied Bifurcation Theory* (2004),
Sect. 10.2; Seydel, *Practical Bifurcation and Stability Analysis* (2010), Sect. 5.

Limitations: a fold located just past the grazing of a switching surface (the survey wheelset's
fold at first flange contact) lies where the shooting map is only C^1 with a very large second
derivative: the derivative is that of the piece on which the fold lies, and both the flow
differences inside and any finite-difference check need steps well below the penetration depth
(a fold that moves across the grazing point under a perturbation has no derivative there).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import linear
from .errors import ParameterError, closest
from .models.params import model_of
from .results import Provenance, Status, to_jsonable
from .units import ms_to_kmh

#: relative step of the central differences of the Jacobian A in p and V: eps^(1/3)
REL_STEP_MATRIX = float(np.finfo(float).eps ** (1.0 / 3.0))
#: relative steps tried for the central differences of the flow in p (see the module docstring)
REL_STEP_FLOW = (1e-4, 1e-5, 1e-6, 1e-7)
#: integrator tolerances of the flows behind dF/dp
FLOW_RTOL = 1e-12
FLOW_ATOL = 1e-14
QUANTITIES = ("vc", "vnl")


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SensitivityResult:
    """Local sensitivities of one critical speed to the model parameters.

    ``derivatives[name]`` is dV/dp [(m/s) per SI unit of the parameter], ``elasticities[name]``
    d ln V / d ln p [-]. ``status`` is SUCCESS, or the status of the critical speed's computation
    when it failed (then every entry is nan).
    """

    quantity: str
    value_ms: float
    names: tuple
    nominal: dict
    units: dict
    derivatives: dict
    elasticities: dict
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def value_kmh(self) -> float:
        return ms_to_kmh(self.value_ms)

    def ranked(self) -> list[dict]:
        """Rows sorted by decreasing |elasticity| (nan last)."""
        def key(n):
            e = self.elasticities[n]
            return -abs(e) if math.isfinite(e) else math.inf

        return [{"name": n, "unit": self.units[n], "value": self.nominal[n], "derivative": self.derivatives[n],
                 "derivative_kmh": ms_to_kmh(self.derivatives[n]), "elasticity": self.elasticities[n]}
                for n in sorted(self.names, key=key)]

    def to_dict(self) -> dict:
        return to_jsonable({
            "quantity": self.quantity, "status": self.status, "message": self.message,
            "value_ms": self.value_ms, "value_kmh": self.value_kmh,
            "elasticities": self.elasticities, "derivatives": self.derivatives,
            "derivative_units": {n: f"(m/s)/({self.units[n]})" for n in self.names},
            "ranked": self.ranked(), "stats": self.stats, "provenance": self.provenance,
        })

    def plot(self, path=None, ax=None, top: int = 12):
        return tornado_plot(self, path=path, ax=ax, top=top)


def tornado_plot(result: SensitivityResult, path=None, ax=None, top: int = 12):
    """Horizontal bars of the ``top`` largest |elasticities| (a tornado chart); returns the figure.
    matplotlib is imported lazily (through ``railhopf.plotting``)."""
    from .plotting import finish, new_axes

    rows = [r for r in result.ranked() if math.isfinite(r["elasticity"]) and r["elasticity"] != 0.0][:top]
    fig, ax = new_axes(ax, figsize=(6.0, 0.35 * max(len(rows), 3) + 1.2))
    names = [r["name"] for r in rows][::-1]
    vals = [r["elasticity"] for r in rows][::-1]
    ax.barh(names, vals, color=["tab:red" if v < 0 else "tab:blue" for v in vals])
    ax.axvline(0.0, color="k", lw=0.8)
    label = "V_c" if result.quantity == "vc" else "V_nl"
    ax.set_xlabel(f"elasticity d ln {label} / d ln p [-]")
    ax.set_title(f"{label} = {result.value_kmh:.2f} km/h")
    return finish(fig, path)


# ---------------------------------------------------------------------------------------------
def check_names(params, names) -> tuple:
    """The parameters to differentiate: None or 'all' = every valued parameter of the model."""
    model = model_of(params)
    allowed = model.valued_parameters
    if names is None or names == "all" or names == ("all",):
        return tuple(allowed)
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = tuple(names)
    if not names:
        raise ParameterError("names is empty; give parameter names or 'all'")
    for n in names:
        if n not in allowed:
            raise ParameterError(f"unknown parameter {n!r}{closest(n, allowed)}; allowed: {', '.join(allowed)}")
    return names


def _step(value: float, rel: float) -> float:
    return rel * max(abs(value), 1e-300) if value != 0.0 else rel


def _packed_pair(params, name: str, h: float):
    """Packed vectors at p + h and p - h in parameter ``name``."""
    model = params.model
    v = float(getattr(params, name))
    k = model.param_index.get(name)
    if k is not None:
        p0 = model.pack(params)
        pp, pm = p0.copy(), p0.copy()
        pp[k] = v + h
        pm[k] = v - h
        return pp, pm
    return model.pack(params.replace(**{name: v + h})), model.pack(params.replace(**{name: v - h}))


def _matrix(model, V, p):
    return linear._S(model).matrix_at(*linear._kernels(model), float(V), p)


def _units(model) -> dict:
    return {p.name: p.unit for p in model.parameters}


def _failed(quantity, params, names, status, message, prov, stats=None):
    nan = float("nan")
    model = params.model
    return SensitivityResult(quantity, nan, names, {n: float(getattr(params, n)) for n in names},
                             {n: _units(model)[n] for n in names}, {n: nan for n in names}, {n: nan for n in names},
                             status, message, prov, stats or {})


def critical_speed_sensitivity(params, names=None, *, vmin: float = linear.VMIN_DEFAULT,
                               vmax: float = linear.VMAX_DEFAULT, xtol: float = 1e-12,
                               rel_step: float = REL_STEP_MATRIX) -> SensitivityResult:
    """dVc/dp and d ln Vc / d ln p of the linear critical speed for each parameter in ``names``.

    Parameters
    ----------
    params : parameter set of a model
    names : iterable of str, 'all' or None (every valued parameter)
    vmin, vmax : search range of the critical speed [m/s]
    xtol : tolerance of the critical speed [m/s] (1e-12: the derivatives are taken at Vc)
    rel_step : relative step of the central differences of A (default eps^(1/3), see module doc)

    Returns
    -------
    SensitivityResult (quantity 'vc'); a range without a Hopf point is a NOT_FOUND status.

    Raises
    ------
    ParameterError for an unknown parameter name (with the closest one).

    Example
    -------
    >>> s = critical_speed_sensitivity(rh.load_preset("survey2012"), ["Kx", "Cy"])  # doctest: +SKIP
    >>> s.elasticities["Kx"]  # doctest: +SKIP
    """
    t0 = time.perf_counter()
    names = check_names(params, names)
    model = params.model
    prov = Provenance.of(params, quantity="vc", vmin_ms=vmin, vmax_ms=vmax, xtol_ms=xtol, rel_step=rel_step)
    cs = linear.critical_speed(params, vmin=vmin, vmax=vmax, xtol=xtol)
    if not cs.status.ok:
        return _failed("vc", params, names, cs.status, cs.message, prov)
    if cs.kind != "hopf":
        return _failed("vc", params, names, Status.NOT_FOUND, f"no Hopf point: {cs.message}", prov)
    Vc = cs.critical_speed_ms
    p0 = model.pack(params)
    A = _matrix(model, Vc, p0)
    lam, vec = np.linalg.eig(A)
    j = int(np.argmin(np.abs(lam - cs.eigenvalue)))
    lam_c, v = lam[j], vec[:, j]
    lamT, W = np.linalg.eig(A.conj().T)  # left eigenvectors: A^H w = conj(lambda) w
    w = W[:, int(np.argmin(np.abs(lamT - np.conj(lam_c))))]
    wv = np.vdot(w, v)  # w^H v

    def dlam(dA):
        return np.vdot(w, dA @ v) / wv

    hV = rel_step * Vc
    dlam_dV = dlam((_matrix(model, Vc + hV, p0) - _matrix(model, Vc - hV, p0)) / (2 * hV))
    if not abs(dlam_dV.real) > 0:
        return _failed("vc", params, names, Status.NOT_FOUND,
                       "the critical eigenvalue crosses the imaginary axis with zero speed (degenerate Hopf)", prov)
    der, ela = {}, {}
    for n in names:
        val = float(getattr(params, n))
        h = _step(val, rel_step)
        pp, pm = _packed_pair(params, n, h)
        d = -dlam((_matrix(model, Vc, pp) - _matrix(model, Vc, pm)) / (2 * h)).real / dlam_dV.real
        der[n] = float(d)
        ela[n] = float(d * val / Vc)
    units = _units(model)
    stats = {"time_s": time.perf_counter() - t0, "eigenvalue_real_per_s": float(lam_c.real),
             "eigenvalue_imag_rad_s": float(lam_c.imag), "dlambda_dV_real": float(dlam_dV.real),
             "dlambda_dV_imag": float(dlam_dV.imag)}
    return SensitivityResult("vc", Vc, names, {n: float(getattr(params, n)) for n in names},
                             {n: units[n] for n in names}, der, ela, Status.SUCCESS,
                             f"Hopf at {cs.critical_speed_kmh:.6f} km/h; {len(names)} derivatives", prov, stats)


# ---------------------------------------------------------------------------------------------
def fold_sensitivity(problem, z, names, *, rtol: float = FLOW_RTOL, atol: float = FLOW_ATOL,
                     rel_step=REL_STEP_FLOW) -> tuple[dict, dict]:
    """dV/dp at a fold of cycles z = (x0, T, V) of ``problem`` (continued in V).

    ``rel_step``: one relative step of the flow differences, or decreasing steps to choose from
    (the one on the plateau, see the module docstring).

    Returns (derivatives, diagnostics) with diagnostics the smallest two singular values of the
    scaled dF/d(x0, T) (the first ~0 at a fold) and psi . dF/dV.
    """
    from .continuation.newton import residual_scale, scaled_jacobian
    from .continuation.shooting import IntegratorSettings, _flow, evaluate

    d = problem.dim
    params = problem.params
    settings = IntegratorSettings(rtol=rtol, atol=atol)
    ev = evaluate(problem, z, settings, jacobian=True)
    if not ev.ok:  # a numerical failure is a status of the caller's result, not an exception
        return {n: float("nan") for n in names}, {"error": f"the shooting flow failed at the fold (code {ev.status_code})"}
    Jw = scaled_jacobian(problem, ev.jacobian)
    U, s, _ = np.linalg.svd(Jw[:, : d + 1])
    psi = U[:, -1] / residual_scale(problem)  # left null vector, for the unscaled residual
    F_V = ev.jacobian[:, d + 1]
    denom = float(psi @ F_V)
    x0, T, V = np.asarray(z[:d], float), float(z[d]), float(z[d + 1])
    def at_step(n, rel):
        val = float(getattr(params, n))
        h = _step(val, rel)
        pp, pm = _packed_pair(params, n, h)
        fp = _flow(problem.with_packed(pp), x0, T, V, settings, False)
        fm = _flow(problem.with_packed(pm), x0, T, V, settings, False)
        if int(fp[0]) != 0 or int(fm[0]) != 0:
            return float("nan")
        F_p = (np.asarray(fp[1]) - np.asarray(fm[1])) / (2 * h)  # the phase row does not depend on p
        return float(-(psi[:d] @ F_p) / denom)

    steps = rel_step if isinstance(rel_step, (tuple, list)) else (rel_step,)
    der, chosen = {}, {}
    for n in names:
        vals = [at_step(n, r) for r in steps]
        if len(vals) == 1:
            der[n], chosen[n] = vals[0], steps[0]
            continue
        # the step whose value agrees best with the next smaller one: large steps leave the linear
        # range of the flow (contact time ~ sqrt(penetration)), small ones drown in its noise
        gaps = [abs(vals[k] - vals[k + 1]) if np.isfinite(vals[k]) and np.isfinite(vals[k + 1]) else np.inf
                for k in range(len(vals) - 1)]
        k = int(np.argmin(gaps))
        der[n], chosen[n] = (vals[k + 1], steps[k + 1]) if np.isfinite(gaps[k]) else (float("nan"), None)
    return der, {"singular_values": [float(s[-1]), float(s[-2])], "psi_dot_dFdV": denom, "rel_steps": chosen}


def nonlinear_critical_speed_sensitivity(params, names=None, *, vmin: float, vmax: float, options=None,
                                         branch=None) -> SensitivityResult:
    """dV_nl/dp and d ln V_nl / d ln p of the nonlinear critical speed (lowest speed with a cycle).

    Parameters
    ----------
    params : parameter set of a model
    names : iterable of str, 'all' or None (every valued parameter)
    vmin, vmax : speed range of the branch of cycles [m/s] (it must contain the Hopf point)
    options : ContinuationOptions of the branch (default: the defaults, with fold detection only)
    branch : an already computed CycleBranch of ``params`` in V (then vmin/vmax only label it)

    Returns
    -------
    SensitivityResult (quantity 'vnl'). V_nl at a fold: the fold condition's derivative. V_nl at a
    supercritical Hopf point: the Hopf derivatives. A failed branch is its status.
    """
    from dataclasses import replace as dc_replace

    from .continuation import ContinuationOptions, continue_hunting, cycle_problem

    t0 = time.perf_counter()
    names = check_names(params, names)
    if options is None:
        options = ContinuationOptions(detect=("fold",))
    prov = Provenance.of(params, options, quantity="vnl", vmin_ms=vmin, vmax_ms=vmax, rel_step=REL_STEP_FLOW,
                         flow_rtol=FLOW_RTOL)
    if branch is None:
        branch = continue_hunting(params, vmin=vmin, vmax=vmax, start="hopf", options=options)
    vnl = branch.nonlinear_critical_speed_ms
    if branch.values.size == 0 or not math.isfinite(vnl):
        st = branch.status if not branch.status.ok else Status.NOT_FOUND
        return _failed("vnl", params, names, st, f"no branch of cycles: {branch.message}", prov)
    folds = [f for f in branch.folds if f.status.ok]
    fold = min(folds, key=lambda f: f.value) if folds else None
    hopf = branch.hopf
    units = _units(model_of(params))
    nominal = {n: float(getattr(params, n)) for n in names}
    if fold is None or (hopf is not None and hopf.status.ok and hopf.value <= fold.value):
        if branch.folds and not folds:
            return _failed("vnl", params, names, Status.BRACKETED, "the fold of cycles was only bracketed", prov)
        s = critical_speed_sensitivity(params, names, vmin=vmin, vmax=vmax)
        return dc_replace(s, quantity="vnl", message=f"V_nl is the Hopf point ({branch.hopf_type}): " + s.message,
                          provenance=prov, stats={**s.stats, "at": "hopf", "time_s": time.perf_counter() - t0})
    problem = cycle_problem(params, "V")
    z = np.concatenate([fold.x0, [fold.period_s, fold.value]])
    der, diag = fold_sensitivity(problem, z, names)
    ela = {n: (float(der[n] * nominal[n] / fold.value)) for n in names}
    st = Status.SUCCESS if all(math.isfinite(v) for v in der.values()) else Status.NOT_CONVERGED
    stats = {"time_s": time.perf_counter() - t0, "at": "fold", "fold_max_abs_lateral_m": fold.max_abs_lateral_m,
             "fold_period_s": fold.period_s, **diag}
    msg = f"fold of cycles at {ms_to_kmh(fold.value):.6f} km/h; {len(names)} derivatives"
    if not st.ok:
        bad = [n for n in names if not math.isfinite(der[n])]
        msg += f"; no derivative for {', '.join(bad)} ({diag.get('error', 'a perturbed flow failed')})"
    return SensitivityResult("vnl", float(fold.value), names, nominal, {n: units[n] for n in names}, der, ela, st,
                             msg, prov, stats)


def sensitivity(params, quantity: str = "vc", names=None, *, vmin: float = linear.VMIN_DEFAULT,
                vmax: float = linear.VMAX_DEFAULT, options=None) -> SensitivityResult:
    """Sensitivities of ``quantity`` ('vc' or 'vnl') -- see the two functions it calls."""
    if quantity not in QUANTITIES:
        raise ParameterError(f"quantity={quantity!r} is unknown{closest(str(quantity), QUANTITIES)}; "
                             f"allowed: {', '.join(QUANTITIES)}")
    if quantity == "vc":
        return critical_speed_sensitivity(params, names, vmin=vmin, vmax=vmax)
    return nonlinear_critical_speed_sensitivity(params, names, vmin=vmin, vmax=vmax, options=options)


__all__ = ["SensitivityResult", "tornado_plot", "critical_speed_sensitivity", "fold_sensitivity",
           "nonlinear_critical_speed_sensitivity", "sensitivity", "check_names", "QUANTITIES",
           "REL_STEP_MATRIX", "REL_STEP_FLOW"]
