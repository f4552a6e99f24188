"""The compiled integrator: adaptive DOP853 with dense output and exact location of the switches.

One kernel serves every model (its compiled functions arrive as first-class function values of
the fixed types of ``railhopf.models.kernels``, so numba's on-disk cache stays valid across
processes) and every user: ``simulate`` (time histories), the sweeps (steady measures only), and
the shooting/continuation code (``flow`` with the variational equations).

Method (Hairer, Norsett & Wanner, *Solving ODEs I*, Sec. II.4, II.6, II.10; the step-size
controller, error norm and first-step heuristic are those of ``scipy.integrate.DOP853`` so the
two can be stepped in lockstep, see tests/simulate/test_sim_lockstep.py):

* 12-stage order-8 step, error from the embedded 5th/3rd-order pair (the "8(5,3)" norm),
  RMS norm with scale ``atol + rtol * max(|z|, |z_new|)``, factor ``0.9 err^(-1/8)`` limited to
  [0.2, 10] and to <= 1 right after a rejection.
* 7th-order dense output from three extra stages, built only for a step in which something has
  to be located (a switch, an extremum, a save point) -- as scipy does for events.
* Switching surfaces (the model's ``switch_values``, each g_k = x[c_k] - const): the vector
  field is continuous there but its Jacobian jumps, so a step across a surface loses the
  method's order. When a surface changes sign in an accepted step (or at an interior extremum
  of the lateral component, which catches a flange touch that enters and leaves within one
  step), the crossing is located by Brent's method on the dense output (to ~1e-13 s), the step
  is *recomputed* from its start with the shortened length so that it ends on the surface, and
  the next step restarts there from a fresh evaluation of f (no reuse of the FSAL stage: the
  "made_jump" of diffrax). A trial whose error estimate exceeds ``ERR_LOCATE`` (1.7e5) is
  rejected by the step control before anything is located on its interpolant. Because f is
  continuous across the surfaces no saltation matrix is needed for the variational equations. Each crossing is recorded (time, surface, direction).
* A side memory per surface makes the location robust when the restart point lies a rounding
  error on the old side; a touch that cannot be resolved (entering and leaving a surface within
  a bracket too small to sample) is recorded at the step start and not truncated. If the surface
  so switched at t is to be switched back at t by a trial that ends (or turns) beyond the
  projection window, the excursion was only shorter than the samples (a stiff flange turning a
  grazing cycle back within ~1e-5 s): the trial is retried 16 times shorter instead, down to
  ``T_TOUCH_MIN``, which brackets the exit.
* Tracked components (``track``; the model's lateral channel first): every interior extremum is
  located on the dense output and recorded, their extremes over the tail window are kept, and
  the maxima of the lateral channel with a positive value are the Poincare points.

State vector ``z`` (length n):

* plain mode: ``z = x`` (n = d = the model's state dimension);
* variational mode: ``z = [x (d), Phi (d*d), dx/dV (d)]`` with ``Phi`` stored **column-major**
  (``Phi[:, j] = z[d + j*d : d + (j+1)*d]``, the column j is the tangent along x0_j), integrated
  with Phi' = J(x) Phi, s' = J(x) s + df/dV. Because the variational equations are advanced by
  the same Runge-Kutta formulas at the same stages, Phi is the exact derivative of the discrete
  map for the chosen steps (internal differentiation), which is what Newton wants. Error
  control uses the state part only (the first ``d`` entries), documented in docs/integrator.md.

Speed may vary in time, V(t) = V0 + dVdt (t - t0) (the ramp method); every stage uses V at its
own time.

Status codes (mapped once to ``railhopf.results.Status`` in ``railhopf.simulation.options``):
ST_SUCCESS, ST_DIVERGED, ST_MAX_STEPS, ST_STEP_TOO_SMALL, ST_BAD_SPEED, ST_INTERRUPTED.

``integrate`` runs without the GIL and reads ``stop[0]`` before every step: another thread sets
it to end the run early with ST_INTERRUPTED and everything integrated so far (Ctrl-C during a
long run, which the interpreter cannot deliver while compiled code runs in its thread).

Where things are: ``integrate`` sets up the work arrays (bundled as ``Eval``, ``Work``,
``Records``, ``Setup``) and grows the outputs; ``_step_loop`` runs the steps, each made of
``_attempt_step`` (trial and error norm), ``_aim_at_switch`` (the switch aiming),
``_control_step`` (step-size control), ``_land_on_switch``, ``_commit_events`` (extrema,
crossings, tail statistics), ``_store_samples`` and ``_commit_step``. Below them: the step
(``_rk_step``, ``_rk_step45``), the dense output (``_dense``, ``_dense_eval``), the event
location (``_locate_switch``, ``_extrema``, ``_brent``) and f itself (``_fz``). Everything that
calls the model's kernels stays in this one module: it is the template of the specialised
engines (``engines.py``).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from railhopf.compiled import tableaux as T  # absolute: this source is also a template (engines.py)

# --- status codes and flags ------------------------------------------------------------------
ST_SUCCESS = 0         # reached the end time (or v_stop)
ST_DIVERGED = 1        # |x_i| > xlim_i or a non-finite state, step size or error norm
ST_MAX_STEPS = 2       # the cap on accepted steps was reached before the end time
ST_STEP_TOO_SMALL = 3  # the step size fell below 10 ulp of t
ST_BAD_SPEED = 4       # the speed ramp would reach V <= 0 before the end time (nothing integrated)
ST_INTERRUPTED = 5     # stop[0] was set by another thread: ended early at the last accepted step

STOP_END_TIME = 0      # stop reason: t reached t1
STOP_V_STOP = 1        # stop reason: the ramp speed reached v_stop (status SUCCESS)

REC_NONE = 0           # store no trajectory (steady measures only)
REC_STEPS = 1          # store every step end (and every switch point)
REC_GRID = 2           # store on the uniform grid t0 + k save_dt (dense output)

TAIL_MAX, TAIL_MIN = 0, 1  # columns of the tail statistics (one row per tracked component)

#: the fields of what ``integrate`` returns (a plain tuple in compiled code: boxing a named tuple
#: into Python costs ~1 us per field; callers name it with ``Run._make``). ``stats`` = [n_accepted, n_rejected, n_rhs, n_switch]; ``ts``/``xs``
#: the stored samples (state part only); the crossings (time, surface index, direction +1 if the
#: switch function increases); the Poincare points (maxima of the lateral channel track[0] with a
#: positive value: times and states); ``tail`` (len(track), 2) = max and min of each tracked
#: component over [max(t_tail, t0), t_end]; every interior extremum of a tracked component
#: (time, slot in ``track``, value), all located on the dense output.
Run = namedtuple("Run", ["status", "stop_reason", "t_end", "z_end", "stats", "ts", "xs", "cross_t", "cross_k",
                         "cross_dir", "poinc_t", "poinc_x", "tail", "ext_t", "ext_k", "ext_v"])
#: the fields of what ``flow`` returns (``Flow._make``; Phi and dxdV are NaN without the
#: variational equations)
Flow = namedtuple("Flow", ["status", "xT", "Phi", "dxdV", "y_max", "y_min", "n_accepted", "n_rejected", "n_rhs",
                           "n_switch", "tail"])

# --- the work arrays, bundled for the step loop and its inlined units (inside them the fields are
# plain array values). The compiled helpers below the units (the step, the dense output, the event
# location) take the arrays one by one, as integrate passed them before the step loop had units:
# each call from the step loop passes ~20 arrays whose metadata it holds only as arguments, so the
# hot paths call them only when there is work (see _aim_at_switch) ----------------------------------
#: what evaluating f in the integrator's current mode needs (see _fz): the Jacobian J (d, d), work
#: vectors fv, xw (d) and gw (ns), the side memory ``side`` (ns, +1/-1 per surface) and the
#: surfaces g_k = x[swc[k]] - gc[k]
Eval = namedtuple("Eval", ["J", "fv", "xw", "side", "gw", "swc", "gc"])
#: the work arrays of the step: the stages Kst (16 rows for DOP853, 7 for RK45), the dense-output
#: coefficients F (7, n), a stage argument tmp (n), an interpolated state xs, the switch values
#: gv (scratch), gnew (at the step end) and gext (at an extremum), and the Eval bundle ev
Work = namedtuple("Work", ["Kst", "F", "tmp", "xs", "gv", "gnew", "gext", "ev"])
#: the event records (grown outside the step loop): crossings (time, surface, direction),
#: Poincare points (time, state) and extrema (time, slot in ``track``, value), as in :data:`Run`
Records = namedtuple("Records", ["cross_t", "cross_k", "cross_dir", "poinc_t", "poinc_x", "ext_t", "ext_k", "ext_v"])
#: the run's settings as the step loop reads them (those of :func:`integrate`; hmax inf for none,
#: n_grid the number of grid samples, m the components in the error norm)
Setup = namedtuple("Setup", ["t0", "t1", "rtol", "atol", "hmax", "max_steps", "switching", "record", "save_dt", "n_grid",
                             "t_tail", "meth", "m"])

# --- tableau as compile-time constants -----------------------------------------------------
_C = np.ascontiguousarray(T.C, dtype=np.float64)
_A = np.ascontiguousarray(T.A, dtype=np.float64)
_B = np.ascontiguousarray(T.B, dtype=np.float64)
_E3 = np.ascontiguousarray(T.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(T.E5, dtype=np.float64)
_D = np.ascontiguousarray(T.D, dtype=np.float64)
# reassociation and fused multiply-add in the stage sums only: no 'nnan'/'ninf', so the NaN
# and overflow checks of the step loop keep working. Every kernel uses error_model="numpy": a
# division by zero gives inf/nan (caught as divergence) instead of raising, and the
# zero-divisor branches are gone from the hot loop.
_FM = {"reassoc", "contract"}
# Every helper that allocates nothing is compiled with _nrt=False (no reference counting): with
# NRT on, each call with array arguments inside the step loop did an atomic incref/decref per
# array, which was ~70 % of the run time (measured with gdb samples: NRT_incref/NRT_decref).
# Only integrate, flow and _grow1/_grow2 allocate and keep NRT. The units of the step loop
# (_attempt_step ... _commit_step) are inline="always": numba inlines them at the IR level, so
# they cost no call (a call with ~20 arrays cost ~0.3 us, half of a 20 s run when it was made on
# every step); only the step itself and the event helpers are real calls.
_NST = 12           # stages of the step
_NEXT = 16          # stages including the dense-output extension
_C45 = np.ascontiguousarray(T.RK45_C, dtype=np.float64)
_A45 = np.ascontiguousarray(T.RK45_A, dtype=np.float64)
_E45 = np.ascontiguousarray(T.RK45_E, dtype=np.float64)
_D45 = np.ascontiguousarray(T.RK45_D, dtype=np.float64)
_NST45 = 6          # stages of an RK45 step (the seventh, f(t + h, y_new), is the next step's first)

METHOD_DOP853 = 0   # the ``method`` argument of integrate
METHOD_RK45 = 1

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERR_EXP = -1.0 / 8.0          # -1 / (error estimator order 7 + 1)
ERR_EXP45 = -1.0 / 5.0        # RK45: -1 / (4 + 1)
T_ROOT_TOL = 1e-13            # [s] absolute tolerance of the crossing/extremum times
T_ZERO_LEN = 1e-12            # [s] a crossing this close to the step start is taken at the start
T_LAND = 2e-12                # [s] an aimed step ending this close before the surface switches there
RESTART_FRACTION = 0.6        # least first step after a switch, relative to the proposal before it
MAX_AIMS = 8                  # trials per step spent aiming at a crossing before plain step control
TOUCH_SAMPLES = 16            # interior points at which an unbracketed crossing is looked for
T_TOUCH_MIN = 1e-9            # [s] a touch shorter than the sample spacing is resolved down to this
# A trial whose error estimate is beyond this (1.7e5, where the controller cuts the step by its
# largest factor) is rejected before anything is located on its interpolant (see the step loop)
ERR_LOCATE = (SAFETY / MIN_FACTOR) ** 8
ERR_LOCATE45 = (SAFETY / MIN_FACTOR) ** 5   # RK45: its error exponent is -1/5
# A stage closer than this (relative) to a surface, or beyond it, is evaluated in the current mode
# at this distance on the mode's side; it exceeds the 1e-9 delta window in which the wheelset's
# flange_stiffness picks the side from the direction of motion.
PROJ_OFFSET = 1e-8


# --- kernel binding: ``kf`` is what every helper receives, and the kernels are reached only
# --- kernel binding: ``kf`` is what every helper receives, and the kernels are reached only
# through _rhs(kf) ... _swv(kf). A specialised engine (railhopf.compiled.engines) replaces this block by
# one in which kf is a tuple of plain ints and _rhs(kf) ... return the model's own compiled
# functions as compile-time constants: the kernels inline, and no helper has a function-typed
# argument (which would make its on-disk cache entry unusable in another process) ---------------
# BEGIN KERNEL BINDING
@njit(cache=True, inline="always", _nrt=False)
def _bind(rhs, jac, dfdV, switch_values):
    return (rhs, jac, dfdV, switch_values)


@njit(cache=True, inline="always", _nrt=False)
def _rhs(kf):
    return kf[0]


@njit(cache=True, inline="always", _nrt=False)
def _jac(kf):
    return kf[1]


@njit(cache=True, inline="always", _nrt=False)
def _dfdV(kf):
    return kf[2]


@njit(cache=True, inline="always", _nrt=False)
def _swv(kf):
    return kf[3]
# END KERNEL BINDING


# --- right-hand side of the (possibly augmented) system ---------------------------------------
@njit(cache=True, fastmath=_FM, inline="always", error_model="numpy", _nrt=False)
def _fz(kf, d, variational, z, V, p, out, J, mode, fv, xw, side, gw, swc, gc):
    """f(z) for plain or variational mode (layout in the module docstring), evaluated in the
    integrator's current *mode* when switching is on.

    ``kf`` = (rhs, jac, dfdV, switch_values) of the model; surface k is g_k = x[swc[k]] - gc[k].
    ``mode`` > 0 selects mode-aware evaluation with ``mode`` surfaces; ``fv`` (d), ``xw`` (d) and
    ``gw`` (ns) are work arrays, ``side`` (ns) is the side memory of the integrator. The stages of
    a step that ends on (or starts from) a surface are low-order approximations and can lie up to
    ~1e-6 m on the far side of it. Evaluated there, f and J would belong to the other mode: f is
    continuous, but the kink still costs the step its order and an error that the embedded
    estimate does not see, and J jumps (an O(h * jump) error of the variational equations: ~1 %
    in a monodromy matrix). Such a stage is evaluated with the smooth extension of the current
    mode instead: the switching component is moved onto the mode's side of the surface,
    PROJ_OFFSET from it (state xw), and f(z) = f(xw) + J(xw) (z - xw), J = J(xw).
    The extension is exact for a piecewise-affine law (the flange) and second-order accurate for
    a kink only in the second derivative (the damper surface psid = 0).
    """
    rhs = _rhs(kf)
    if mode == 0 and not variational:  # the common case without switching: nothing but f
        rhs(z, V, p, out)
        return
    jac = _jac(kf)
    projected = False
    if mode > 0:
        # g_k = x[c_k] - gc_k (the contract of a surface); no call of switch_values per stage
        for k in range(mode):
            if side[k] * (z[swc[k]] - gc[k]) < PROJ_OFFSET * (1.0 + abs(z[swc[k]])):
                projected = True
        if projected:  # rare: only stages at or beyond a surface
            for i in range(d):
                xw[i] = z[i]
            for k in range(mode):
                c = swc[k]
                g = xw[c] - gc[k]
                eta = PROJ_OFFSET * (1.0 + abs(xw[c]))
                if side[k] * g < eta:
                    xw[c] = xw[c] - g + side[k] * eta
    if projected:
        jac(xw, V, p, J)
        rhs(xw, V, p, out)
        for i in range(d):
            s = out[i]
            for k in range(d):
                s += J[i, k] * (z[k] - xw[k])
            out[i] = s
    else:
        rhs(z, V, p, out)
        if variational:
            jac(z, V, p, J)
    if variational:
        # Phi' = J Phi over the nonzeros of J only: a vehicle's J is 7-13 % full (a position
        # row has one entry, an acceleration row those of the bodies linked to it), and this
        # product is d times the work of everything else in a stage
        for m in range(d, d + d * d):
            out[m] = 0.0
        for i in range(d):
            for k in range(d):
                a = J[i, k]
                if a != 0.0:
                    for m in range(d, d + d * d, d):
                        out[m + i] += a * z[m + k]
        if projected:
            _dfdV(kf)(xw, V, p, fv)
        else:
            _dfdV(kf)(z, V, p, fv)
        base = d + d * d
        for i in range(d):
            s = fv[i]
            for k in range(d):
                s += J[i, k] * z[base + k]
            out[base + i] = s


@njit(cache=True, error_model="numpy", _nrt=False)
def _speed(t, V0, dVdt, t0):
    return V0 + dVdt * (t - t0)


@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def _rk_step(kf, d, variational, t, z, f, h, V0, dVdt, t0, p, Kst, znew, fnew, tmp, J, mode, fv, xw, side, gw, swc, gc):
    """One DOP853 step of length h from (t, z) with f = f(z); stages into Kst[0:13]."""
    n = z.shape[0]
    for i in range(n):
        Kst[0, i] = f[i]
    for s in range(1, _NST):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * Kst[j, i]
            tmp[i] = z[i] + h * acc
        # stage into fnew (scratch until the end) and copy: cheaper than a row view per stage
        _fz(kf, d, variational, tmp, _speed(t + _C[s] * h, V0, dVdt, t0), p, fnew, J, mode, fv, xw, side, gw, swc, gc)
        for i in range(n):
            Kst[s, i] = fnew[i]
    for i in range(n):
        acc = 0.0
        for j in range(_NST):
            acc += _B[j] * Kst[j, i]
        znew[i] = z[i] + h * acc
    _fz(kf, d, variational, znew, _speed(t + h, V0, dVdt, t0), p, fnew, J, mode, fv, xw, side, gw, swc, gc)
    for i in range(n):
        Kst[_NST, i] = fnew[i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _error_norm(Kst, h, z, znew, rtol, atol, m):
    """scipy's DOP853 error norm over the first m components."""
    e5 = 0.0
    e3 = 0.0
    for i in range(m):
        sc = atol + max(abs(z[i]), abs(znew[i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(_NST + 1):
            a5 += _E5[j] * Kst[j, i]
            a3 += _E3[j] * Kst[j, i]
        a5 /= sc
        a3 /= sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _build_dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw, side, gw, swc, gc):
    """Coefficients F (7 x n) of the 7th-order interpolant on the step just taken."""
    n = z.shape[0]
    for s in range(_NST + 1, _NEXT):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * Kst[j, i]
            tmp[i] = z[i] + h * acc
        _fz(kf, d, variational, tmp, _speed(t + _C[s] * h, V0, dVdt, t0), p, Kst[s], J, mode, fv, xw, side, gw, swc, gc)
    for i in range(n):
        dy = znew[i] - z[i]
        F[0, i] = dy
        F[1, i] = h * f[i] - dy
        F[2, i] = 2.0 * dy - h * (fnew[i] + f[i])
        for r in range(4):
            acc = 0.0
            for j in range(_NEXT):
                acc += _D[r, j] * Kst[j, i]
            F[3 + r, i] = h * acc


# RK45 has its own step, error norm and dense output, so that the DOP853 functions stay as they
# were (a step function holding both methods inlined the model's kernels twice as often)
@njit(cache=True, fastmath=_FM, error_model="numpy", _nrt=False)
def _rk_step45(kf, d, variational, t, z, f, h, V0, dVdt, t0, p, Kst, znew, fnew, tmp, J, mode, fv, xw, side, gw, swc,
               gc):
    """One RK45 step of length h from (t, z) with f = f(z); stages into Kst[0:7], the last
    f(t + h, znew) (first same as last)."""
    n = z.shape[0]
    for i in range(n):
        Kst[0, i] = f[i]
    for s in range(1, _NST45 + 1):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A45[s, j] * Kst[j, i]
            tmp[i] = z[i] + h * acc
        _fz(kf, d, variational, tmp, _speed(t + _C45[s] * h, V0, dVdt, t0), p, fnew, J, mode, fv, xw, side, gw, swc, gc)
        for i in range(n):
            Kst[s, i] = fnew[i]
    for i in range(n):
        znew[i] = tmp[i]  # the last stage's argument is the solution (its weights are B)


@njit(cache=True, error_model="numpy", _nrt=False)
def _error_norm45(Kst, h, z, znew, rtol, atol, m):
    """scipy's RK45 error norm over the first m components."""
    e = 0.0
    for i in range(m):
        sc = atol + max(abs(z[i]), abs(znew[i])) * rtol
        a = 0.0
        for j in range(_NST45 + 1):
            a += _E45[j] * Kst[j, i]
        a *= h / sc
        e += a * a
    return math.sqrt(e / m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _build_dense45(z, f, znew, fnew, h, Kst, F):
    """Coefficients F (7 x n) of RK45's 4th-order interpolant (F[4:] = 0), from the step's stages."""
    n = z.shape[0]
    for i in range(n):
        dy = znew[i] - z[i]
        F[0, i] = dy
        F[1, i] = h * f[i] - dy
        F[2, i] = 2.0 * dy - h * (fnew[i] + f[i])
        acc = 0.0
        for j in range(_NST45 + 1):
            acc += _D45[j] * Kst[j, i]
        F[3, i] = h * acc
        for r in range(4, 7):
            F[r, i] = 0.0


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _method_of(Kst):
    """The method whose stages Kst holds (integrate allocates 7 rows for RK45, 16 for DOP853)."""
    return METHOD_RK45 if Kst.shape[0] == _NST45 + 1 else METHOD_DOP853


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw, side, gw, swc, gc,
           meth):
    """The dense output of the step just taken, by its method; returns the RHS evaluations made."""
    if meth == METHOD_RK45:
        _build_dense45(z, f, znew, fnew, h, Kst, F)
        return 0
    _build_dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw, side, gw, swc,
                 gc)
    return _NEXT - _NST - 1


@njit(cache=True, error_model="numpy", _nrt=False)
def _dense_eval(F, zold, theta, m, out):
    """Interpolated state at theta in [0, 1] of the step (first m components)."""
    for i in range(m):
        v = 0.0
        for r in range(6, -1, -1):
            v += F[r, i]
            if (6 - r) % 2 == 0:
                v *= theta
            else:
                v *= 1.0 - theta
        out[i] = zold[i] + v


@njit(cache=True, error_model="numpy", _nrt=False)
def _dense_comp(F, zold, theta, c):
    """(value, d value / d theta) of component c of the interpolant (forward-mode derivative)."""
    v = 0.0
    dv = 0.0
    for r in range(6, -1, -1):
        v += F[r, c]
        if (6 - r) % 2 == 0:
            dv = dv * theta + v
            v = v * theta
        else:
            dv = dv * (1.0 - theta) - v
            v = v * (1.0 - theta)
    return zold[c] + v, dv


@njit(cache=True, error_model="numpy", _nrt=False)
def _event_value(mode, k, sgn, theta, kf, d, p, F, zold, xs, gv):
    """mode 0: sgn * switch function k; mode 1: d/dtheta of component k (extremum)."""
    if mode == 0:
        _dense_eval(F, zold, theta, d, xs)
        _swv(kf)(xs, p, gv)
        return sgn * gv[k]
    _, dv = _dense_comp(F, zold, theta, k)
    return dv


@njit(cache=True, error_model="numpy", _nrt=False)
def _brent(mode, k, sgn, xa, xb, xtol, kf, d, p, F, zold, xs, gv):
    """Brent's root finder (a port of scipy's brentq) for _event_value on [xa, xb]."""
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    rtol = 4.0 * 2.220446049250313e-16
    fpre = _event_value(mode, k, sgn, xpre, kf, d, p, F, zold, xs, gv)
    fcur = _event_value(mode, k, sgn, xcur, kf, d, p, F, zold, xs, gv)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(200):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        elif sbis > 0.0:
            xcur += delta
        else:
            xcur -= delta
        fcur = _event_value(mode, k, sgn, xcur, kf, d, p, F, zold, xs, gv)
    return xcur


@njit(cache=True, error_model="numpy", _nrt=False)
def _rms_scaled(v, z, rtol, atol, m):
    s = 0.0
    for i in range(m):
        q = v[i] / (atol + abs(z[i]) * rtol)
        s += q * q
    return math.sqrt(s / m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _initial_step(kf, d, variational, t0, z0, f0, t1, hmax, rtol, atol, V0, dVdt, p, tmp, f1, J, mode, fv, xw, side, gw, swc, gc, m,
                  order):
    """First step size of Hairer et al. (Sec. II.4), as scipy's select_initial_step; ``order``
    that of the error estimator (7 for DOP853, 4 for RK45)."""
    n = z0.shape[0]
    interval = abs(t1 - t0)
    d0 = _rms_scaled(z0, z0, rtol, atol, m)
    d1 = _rms_scaled(f0, z0, rtol, atol, m)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        tmp[i] = z0[i] + h0 * f0[i]
    _fz(kf, d, variational, tmp, _speed(t0 + h0, V0, dVdt, t0), p, f1, J, mode, fv, xw, side, gw, swc, gc)
    for i in range(n):
        tmp[i] = f1[i] - f0[i]
    d2 = _rms_scaled(tmp, z0, rtol, atol, m) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1.0))
    return min(100.0 * h0, h1, interval, hmax)


@njit(cache=True, error_model="numpy")
def _grow1(a, m):
    b = np.empty(m, dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True, error_model="numpy")
def _grow2(a, m):
    b = np.empty((m, a.shape[1]), dtype=a.dtype)
    b[: a.shape[0], :] = a
    return b


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _tail_update(tail, x, track):
    """Extend the tail extremes of every tracked component by the state x."""
    for j in range(track.shape[0]):
        v = x[track[j]]
        if v > tail[j, TAIL_MAX]:
            tail[j, TAIL_MAX] = v
        if v < tail[j, TAIL_MIN]:
            tail[j, TAIL_MIN] = v


@njit(cache=True, error_model="numpy", _nrt=False)
def _sign_change(a, b):
    """Derivative sign change across a step: a != 0 and (b opposite to a, or b == 0)."""
    return (a > 0.0 and b <= 0.0) or (a < 0.0 and b >= 0.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _record_crossing(ct, ck, cdir, n_cr, t, k, side):
    """Record the crossing of surface k at time t, flip its side memory; returns the new count.

    The direction is +1 when the switching function increases (it was on the negative side)."""
    ct[n_cr] = t
    ck[n_cr] = k
    cdir[n_cr] = 1 if side[k] < 0.0 else -1
    side[k] = -side[k]
    return n_cr + 1


@njit(cache=True, error_model="numpy", _nrt=False)
def _locate_switch(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw, side, gw,
                   swc, gc, ns, ilat, gnew, gv, gext, xs_buf):
    """Earliest crossing of a switching surface in the trial step [t, t + h].

    A surface k is crossed when its value at the step end is on the other side than ``side[k]``,
    or (two crossings within one step, e.g. a short flange touch) when it is on the other side
    at an interior extremum of the lateral component ``ilat``. Returns ``(k_star, theta_star,
    touch_k, touch_hi, touch_g, n_rhs)``: the surface and the fraction of the step at which it is
    crossed (-1, 2.0 if none), a surface whose crossing could not be bracketed (a touch and
    return; -1 if none) with the fraction of the step that was sampled for it and how far beyond
    the surface the step went (|g| at the end or at the extremum), and the RHS evaluations spent
    on the dense output and whether F was built.
    """
    nr = 0
    built = False
    _swv(kf)(znew, p, gnew)
    theta_e = -1.0
    if _sign_change(f[ilat], fnew[ilat]):
        nr = _dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw,
                          side, gw, swc, gc, _method_of(Kst))
        built = True
        theta_e = _brent(1, ilat, 1.0, 0.0, 1.0, T_ROOT_TOL / h, kf, d, p, F, z, xs_buf, gv)
        _dense_eval(F, z, theta_e, d, xs_buf)
        _swv(kf)(xs_buf, p, gext)
    theta_star = 2.0
    k_star = -1
    touch_k = -1
    touch_hi = 0.0
    touch_g = 0.0
    for k in range(ns):
        hi = -1.0
        far = 0.0
        if side[k] * gnew[k] < 0.0:
            hi = 1.0
            far = abs(gnew[k])
        elif theta_e >= 0.0 and side[k] * gext[k] < 0.0:
            hi = theta_e
            far = abs(gext[k])
        if hi < 0.0:
            continue
        if not built:
            nr = _dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv,
                              xw, side, gw, swc, gc, _method_of(Kst))
            built = True
        lo = 0.0
        glo = _event_value(0, k, side[k], 0.0, kf, d, p, F, z, xs_buf, gv)
        if glo <= 0.0:
            # the step starts a rounding error on the old side (just after a switch): bracket
            # from an interior point on the current side, else it is an unresolvable touch
            found = False
            for q in range(1, TOUCH_SAMPLES):
                th = hi * q / TOUCH_SAMPLES
                if _event_value(0, k, side[k], th, kf, d, p, F, z, xs_buf, gv) > 0.0:
                    lo = th
                    found = True
                    break
            if not found:
                touch_k = k
                touch_hi = hi
                touch_g = far
                continue
        root = _brent(0, k, side[k], lo, hi, T_ROOT_TOL / h, kf, d, p, F, z, xs_buf, gv)
        if root < theta_star:
            theta_star = root
            k_star = k
    return k_star, theta_star, touch_k, touch_hi, touch_g, nr, built


@njit(cache=True, error_model="numpy", _nrt=False)
def _extrema(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv, xw, side, gw, swc, gc,
             dense_ok, track, t_tail, tail, xs_buf, gv, et, ek, ev, n_e, pt, px, n_pc):
    """Locate every interior extremum of the tracked components in the committed step [t, t+h].

    The maxima of the lateral channel (track[0]) with a positive value are Poincare points
    (section d x_lat / dt = 0 from + to -). Returns ``(dense_ok, n_e, n_pc, n_rhs)``.
    """
    nr = 0
    for j in range(track.shape[0]):
        c = track[j]
        if not _sign_change(f[c], fnew[c]):
            continue
        if not dense_ok:
            nr += _dense(kf, d, variational, t, z, f, znew, fnew, h, V0, dVdt, t0, p, Kst, F, tmp, J, mode, fv,
                               xw, side, gw, swc, gc, _method_of(Kst))
            dense_ok = True
        th = _brent(1, c, 1.0, 0.0, 1.0, T_ROOT_TOL / h, kf, d, p, F, z, xs_buf, gv)
        te = t + th * h
        if j == 0:
            _dense_eval(F, z, th, d, xs_buf)
            v = xs_buf[c]
        else:
            v, _ = _dense_comp(F, z, th, c)
        if te >= t_tail:
            if v > tail[j, TAIL_MAX]:
                tail[j, TAIL_MAX] = v
            if v < tail[j, TAIL_MIN]:
                tail[j, TAIL_MIN] = v
        et[n_e] = te
        ek[n_e] = j
        ev[n_e] = v
        n_e += 1
        if j == 0 and f[c] > 0.0 and v > 0.0:
            pt[n_pc] = te
            for i in range(d):
                px[n_pc, i] = xs_buf[i]
            n_pc += 1
    return dense_ok, n_e, n_pc, nr


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _out_of_bounds(z, n, d, xlim):
    """A non-finite entry of z, or a state beyond its divergence limit."""
    bad = False
    for i in range(n):
        if not math.isfinite(z[i]):
            bad = True
    for i in range(d):
        if abs(z[i]) > xlim[i]:
            bad = True
    return bad


# --- the units of the step loop ------------------------------------------------------------------
# Each is inline="always" (inlined into integrate at the IR level: no call, no argument passing)
# and compiled with integrate's flags, so lifting code into them changes no result.
@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _attempt_step(kf, d, variational, t, t1, z, f, h_abs, ramp, p, znew, fnew, mode, W, rtol, atol, m, meth):
    """One trial step of length h_abs from (t, z), cut to end at t1: state and f at its end into
    znew/fnew, its stages into W.Kst. Returns ``(h, t_new, err)``, err the method's error norm."""
    t_new = t + h_abs
    if t_new > t1:
        t_new = t1
    h = t_new - t
    if meth == METHOD_RK45:
        _rk_step45(kf, d, variational, t, z, f, h, ramp[0], ramp[1], ramp[2], p, W.Kst, znew, fnew, W.tmp, W.ev.J, mode,
                   W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc)
        err = _error_norm45(W.Kst, h, z, znew, rtol, atol, m)
    else:
        _rk_step(kf, d, variational, t, z, f, h, ramp[0], ramp[1], ramp[2], p, W.Kst, znew, fnew, W.tmp, W.ev.J, mode,
                 W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc)
        err = _error_norm(W.Kst, h, z, znew, rtol, atol, m)
    return h, t_new, err


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _aim_at_switch(kf, d, variational, t, z, f, znew, fnew, h, h_abs, min_step, ramp, p, mode, W, ns, ilat,
                   n_aim, flipped, k_aim, aim_limited, t_cross, rec, n_cr, n_rej, n_rhs):
    """The switch aiming of one trial [t, t + h]: locate its earliest crossing on the interpolant
    and decide what the step does next.

    A trial that crosses a surface has an error estimate polluted by the kink, so it is neither
    accepted nor rejected on it: it is retried with the length that ends on the crossing. The
    retry's own crossing estimate is far more accurate (little of it lies beyond the kink); the
    iteration stops when the step ends on the surface to within T_ROOT_TOL, typically after 2-3
    trials. A trial that only touched a surface, or whose crossing lies at t itself, switches
    side at t (recorded, fresh f) and retries.

    The aiming state of the step: ``n_aim`` trials spent aiming, ``flipped`` the surface last
    switched at t (-1: none), ``k_aim`` the surface aimed at and ``aim_limited`` whether the step
    length was set by aiming. Returns ``(retry, h_abs, k_star, t_cross, dense_ok, n_aim, flipped,
    k_aim, aim_limited, n_cr, n_rej, n_rhs)``: retry with step h_abs, or go on to the step control
    with this trial, which ends on surface k_star at t_cross (-1: on none).
    """
    side, swc = W.ev.side, W.ev.swc
    gnew = W.gnew
    # most trials cross nothing: that is decided here, and _locate_switch (a call whose ~20 array
    # arguments the step loop cannot pass as constants, as integrate could) runs only on the rest
    _swv(kf)(znew, p, gnew)
    crossed = _sign_change(f[ilat], fnew[ilat])
    for k in range(ns):
        if side[k] * gnew[k] < 0.0:
            crossed = True
    if crossed:
        k_star, theta_star, touch_k, touch_hi, touch_g, nr, dense_ok = _locate_switch(
            kf, d, variational, t, z, f, znew, fnew, h, ramp[0], ramp[1], ramp[2], p, W.Kst, W.F, W.tmp, W.ev.J, mode,
            W.ev.fv, W.ev.xw, side, W.ev.gw, swc, W.ev.gc, ns, ilat, gnew, W.gv, W.gext, W.xs)
    else:
        k_star, theta_star, touch_k, touch_hi, touch_g, nr, dense_ok = -1, 2.0, -1, 0.0, 0.0, 0, False
    n_rhs += nr
    k_now = touch_k
    frac = touch_hi
    far = touch_g
    if k_now < 0 and k_star >= 0 and theta_star * h <= max(T_ZERO_LEN, min_step):
        k_now = k_star
        frac = 1.0
        far = abs(gnew[k_star]) if side[k_star] * gnew[k_star] < 0.0 else 0.0
    if (k_now >= 0 and k_now == flipped and frac * h / TOUCH_SAMPLES > T_TOUCH_MIN
            and far > PROJ_OFFSET * (1.0 + abs(z[swc[k_now]]))):
        # the surface just switched at t is to be switched back at t (a touch that was not
        # bracketed, or a crossing at t itself): the excursion into the new side is shorter than
        # the trial resolves (a flange touch of a few 1e-5 s with a stiff contact), while the
        # trial ends (or turns) more than the projection window beyond the surface. Switching
        # back would alternate sides at one instant until MAX_AIMS and then step across the
        # kink; retry on this side with a step 16 times shorter instead, which brackets the
        # exit. (Rounding-level excursions, e.g. at an equilibrium on a surface, are switched
        # back as before.)
        return (True, frac * h / TOUCH_SAMPLES, -1, t_cross, dense_ok, n_aim + 1, flipped, k_aim, True, n_cr,
                n_rej + 1, n_rhs)
    if k_now >= 0:
        n_cr = _record_crossing(rec.cross_t, rec.cross_k, rec.cross_dir, n_cr, t, k_now, side)
        # fresh first stage on the new side (its variational part changes)
        _fz(kf, d, variational, z, _speed(t, ramp[0], ramp[1], ramp[2]), p, f, W.ev.J, mode, W.ev.fv, W.ev.xw,
            W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc)
        return True, h_abs, -1, t_cross, dense_ok, n_aim + 1, k_now, k_aim, aim_limited, n_cr, n_rej, n_rhs + 1
    if k_star >= 0:
        dt_star = theta_star * h
        if h - dt_star > T_ROOT_TOL:
            return True, dt_star, -1, t_cross, dense_ok, n_aim + 1, flipped, k_star, True, n_cr, n_rej + 1, n_rhs
        t_cross = t + dt_star  # this trial ends on the surface
    return False, h_abs, k_star, t_cross, dense_ok, n_aim, flipped, k_aim, aim_limited, n_cr, n_rej, n_rhs


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _control_step(err, h_abs, rejected, meth):
    """scipy's step-size control of a trial of length h_abs with error norm err (``rejected``:
    a trial of this step was rejected before). Returns ``(accepted, h_abs, h_next)``: accepted
    with the proposal h_next for the next step, or rejected with the length h_abs to retry."""
    if err < 1.0:  # False for NaN: a non-finite trial is rejected
        if err == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * (err ** ERR_EXP if meth == METHOD_DOP853 else err ** ERR_EXP45))
        if rejected:
            factor = min(1.0, factor)
        return True, h_abs, h_abs * factor
    if math.isfinite(err):
        h_abs *= max(MIN_FACTOR, SAFETY * (err ** ERR_EXP if meth == METHOD_DOP853 else err ** ERR_EXP45))
    else:
        h_abs *= MIN_FACTOR
    return False, h_abs, h_abs


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _land_on_switch(kf, p, znew, fnew, W, k_star, k_aim, aim_limited, t_new, t_cross):
    """Whether the accepted step [t, t_new] ends on a surface, and which and when: ``(truncated,
    k_star, t_cross)``. A step aimed at surface k_aim that stopped a hair short of it (within
    T_LAND, moving towards it) switches there rather than spend a trial on a zero-length step."""
    if k_star >= 0:
        return True, k_star, t_cross
    if aim_limited and k_aim >= 0:
        side, swc, gnew = W.ev.side, W.ev.swc, W.gnew
        _swv(kf)(znew, p, gnew)
        gd = fnew[swc[k_aim]]  # dg/dt (g = x_c - const)
        gk = gnew[k_aim]
        if side[k_aim] * gk > 0.0 and side[k_aim] * gd < 0.0 and abs(gk) <= abs(gd) * T_LAND:
            return True, k_aim, t_new + abs(gk / gd)
    return False, k_star, t_cross


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _commit_events(kf, d, variational, t, z, f, znew, fnew, h, t_new, ramp, p, mode, W, meth, dense_ok, track, t_tail,
                   tail, ns, switching, rec, n_e, n_pc, n_cr, n_rhs):
    """The events of the accepted step [t, t_new]: the extrema of the tracked components (and the
    Poincare points), the crossings when they are not located by the step control (switching
    off), and the tail statistics. Builds the dense output only if one is needed and returns
    ``(dense_ok, n_e, n_pc, n_cr, n_rhs)``."""
    any_extremum = False
    for j in range(track.shape[0]):
        if _sign_change(f[track[j]], fnew[track[j]]):
            any_extremum = True
    if any_extremum:
        dense_ok, n_e, n_pc, nr = _extrema(kf, d, variational, t, z, f, znew, fnew, h, ramp[0], ramp[1], ramp[2], p,
                                           W.Kst, W.F, W.tmp, W.ev.J, mode, W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw,
                                           W.ev.swc, W.ev.gc, dense_ok, track, t_tail, tail, W.xs, W.gv, rec.ext_t,
                                           rec.ext_k, rec.ext_v, n_e, rec.poinc_t, rec.poinc_x, n_pc)
        n_rhs += nr
    if ns > 0 and not switching:
        side, gnew = W.ev.side, W.gnew
        _swv(kf)(znew, p, gnew)
        for k in range(ns):
            if side[k] * gnew[k] < 0.0:
                if not dense_ok:
                    n_rhs += _dense(kf, d, variational, t, z, f, znew, fnew, h, ramp[0], ramp[1], ramp[2], p, W.Kst,
                                    W.F, W.tmp, W.ev.J, mode, W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc,
                                    meth)
                    dense_ok = True
                glo = _event_value(0, k, side[k], 0.0, kf, d, p, W.F, z, W.xs, W.gv)
                th = 0.0
                if glo > 0.0:
                    th = _brent(0, k, side[k], 0.0, 1.0, T_ROOT_TOL / h, kf, d, p, W.F, z, W.xs, W.gv)
                n_cr = _record_crossing(rec.cross_t, rec.cross_k, rec.cross_dir, n_cr, t + th * h, k, side)
    # the tail window: its start inside the step, and the step end within it
    if t < t_tail and t_tail < t_new:
        if not dense_ok:
            n_rhs += _dense(kf, d, variational, t, z, f, znew, fnew, h, ramp[0], ramp[1], ramp[2], p, W.Kst, W.F, W.tmp,
                            W.ev.J, mode, W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc, meth)
            dense_ok = True
        _dense_eval(W.F, z, (t_tail - t) / h, d, W.xs)
        _tail_update(tail, W.xs, track)
    if t_new >= t_tail:
        _tail_update(tail, znew, track)
    return dense_ok, n_e, n_pc, n_cr, n_rhs


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _store_samples(kf, d, variational, t, z, f, znew, fnew, h, t_new, t0, t1, ramp, p, mode, W, meth, dense_ok, record,
                   save_dt, n_grid, ts, xs, n_saved, n_rhs):
    """The stored samples of the accepted step [t, t_new]: its end (REC_STEPS), or the grid points
    inside it from the dense output (REC_GRID). Returns ``(dense_ok, n_saved, n_rhs)``."""
    if record == REC_STEPS:
        ts[n_saved] = t_new
        for i in range(d):
            xs[n_saved, i] = znew[i]
        n_saved += 1
    elif record == REC_GRID:
        at_end = t_new >= t1
        while n_saved < n_grid:
            tg = t0 + n_saved * save_dt
            if tg > t_new and not at_end:
                break
            if tg >= t_new:
                for i in range(d):
                    xs[n_saved, i] = znew[i]
            else:
                if not dense_ok:
                    n_rhs += _dense(kf, d, variational, t, z, f, znew, fnew, h, ramp[0], ramp[1], ramp[2], p, W.Kst,
                                    W.F, W.tmp, W.ev.J, mode, W.ev.fv, W.ev.xw, W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc,
                                    meth)
                    dense_ok = True
                _dense_eval(W.F, z, max(0.0, (tg - t) / h), d, W.xs)
                for i in range(d):
                    xs[n_saved, i] = W.xs[i]
            ts[n_saved] = tg
            n_saved += 1
    return dense_ok, n_saved, n_rhs


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _commit_step(kf, d, variational, t_new, z, f, znew, fnew, ramp, p, mode, W, truncated, k_star, t_cross, rec, n_cr,
                 n_rhs):
    """Move (z, f) to the end of the accepted step; one that ends on surface k_star records the
    crossing and restarts on the new side. Returns ``(n_cr, n_rhs)``."""
    if truncated:
        n_cr = _record_crossing(rec.cross_t, rec.cross_k, rec.cross_dir, n_cr, t_cross, k_star, W.ev.side)
    for i in range(z.shape[0]):
        z[i] = znew[i]
        f[i] = fnew[i]
    if truncated:
        # restart on the new side: fresh first stage, no reuse of the FSAL stage (its variational
        # part used the Jacobian of the old side)
        _fz(kf, d, variational, z, _speed(t_new, ramp[0], ramp[1], ramp[2]), p, f, W.ev.J, mode, W.ev.fv, W.ev.xw,
            W.ev.side, W.ev.gw, W.ev.swc, W.ev.gc)
        n_rhs += 1
    return n_cr, n_rhs


@njit(cache=True, error_model="numpy", _nrt=False)
def _step_loop(kf, d, variational, ns, track, p, ramp, mode, setup, z, f, znew, fnew, W, rec, ts, xs, tail, xlim,
               stop, t, h_abs, counts):
    """The step loop of :func:`integrate`, from (t, z, f) with the step proposal h_abs, until the
    end time, a failure, a stop request (``stop[0]``), or output arrays too short for one more step
    (``need_grow``).

    ``counts`` = (n_acc, n_rej, n_rhs, n_cr, n_pc, n_e, n_saved). Returns ``(status, need_grow, t,
    h_abs, counts)``. Compiled without reference counting (it allocates nothing): the bundles
    passed to the inlined units of the loop would otherwise be reference-counted member by
    member at each of them, on every step.
    """
    t0, t1, rtol, atol, hmax_eff, max_steps, switching, record, save_dt, n_grid, t_tail, meth, m = setup
    n_acc, n_rej, n_rhs, n_cr, n_pc, n_e, n_saved = counts
    n = z.shape[0]
    nt = track.shape[0]
    ilat = track[0]
    n_stage_rhs = _NST45 if meth == METHOD_RK45 else _NST
    err_locate = ERR_LOCATE45 if meth == METHOD_RK45 else ERR_LOCATE
    cr_room = MAX_AIMS + ns + 2
    status = ST_SUCCESS
    need_grow = False
    while True:
        if not (t < t1):
            break
        if n_acc >= max_steps:
            status = ST_MAX_STEPS
            break
        if stop[0] != 0:
            status = ST_INTERRUPTED
            break
        if (n_cr + cr_room > rec.cross_t.shape[0] or n_pc + 1 > rec.poinc_t.shape[0]
                or n_e + nt > rec.ext_t.shape[0] or (record == REC_STEPS and n_saved + 1 > ts.shape[0])):
            need_grow = True
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > hmax_eff:
            h_abs = hmax_eff
        elif h_abs < min_step:
            h_abs = min_step

        # --- attempt steps until one is accepted ---
        ok = False
        rejected = False
        h = h_abs
        t_new = t
        h_next = h_abs
        h_pre = h_abs  # step proposal of the smooth region, restored after a switch
        n_aim = 0
        flipped = -1  # the surface last switched at t in this step's trials
        aim_limited = False  # the accepted step length was set by aiming at a crossing
        k_aim = -1
        k_star = -1
        t_cross = t
        dense_ok = False
        while True:
            if not (h_abs >= min_step):  # also True for a NaN step
                h = h_abs
                break
            h, t_new, err = _attempt_step(kf, d, variational, t, t1, z, f, h_abs, ramp, p, znew, fnew, mode, W,
                                          rtol, atol, m, meth)
            h_abs = abs(h)
            n_rhs += n_stage_rhs
            dense_ok = False
            k_star = -1
            # The stages beyond a surface use the current mode's extension, so a trial is one
            # smooth mode and its estimate is honest. One far outside the tolerance (a stiff
            # flange mode entered with the free motion's step: err ~1e13) has an interpolant
            # that places crossings anywhere: aiming on it would spend every trial up to
            # MAX_AIMS and then step across the exit. The step control cuts it first.
            if ns > 0 and switching and n_aim < MAX_AIMS and err <= err_locate:
                (retry, h_abs, k_star, t_cross, dense_ok, n_aim, flipped, k_aim, aim_limited, n_cr, n_rej,
                 n_rhs) = _aim_at_switch(kf, d, variational, t, z, f, znew, fnew, h, h_abs, min_step, ramp, p,
                                         mode, W, ns, ilat, n_aim, flipped, k_aim, aim_limited, t_cross, rec,
                                         n_cr, n_rej, n_rhs)
                if retry:
                    continue
            ok, h_abs, h_next = _control_step(err, h_abs, rejected, meth)
            if ok:
                break
            rejected = True
            aim_limited = False
            n_rej += 1
        if not ok:
            # a collapsing step on a finite state is step_too_small; a NaN step means the
            # state overflowed (inf - inf in the error norm): that is divergence
            status = ST_STEP_TOO_SMALL if math.isfinite(h) else ST_DIVERGED
            break
        truncated, k_star, t_cross = _land_on_switch(kf, p, znew, fnew, W, k_star, k_aim, aim_limited, t_new,
                                                     t_cross)
        if aim_limited and h_next < RESTART_FRACTION * h_pre:
            # the length was set by aiming at a crossing, not by the error: do not let the short
            # step shrink the next one; restart from (a fraction of) the smooth region's proposal
            h_next = RESTART_FRACTION * h_pre

        # --- the accepted step [t, t_new]: events, samples, commit ---
        dense_ok, n_e, n_pc, n_cr, n_rhs = _commit_events(kf, d, variational, t, z, f, znew, fnew, h, t_new, ramp,
                                                          p, mode, W, meth, dense_ok, track, t_tail, tail, ns,
                                                          switching, rec, n_e, n_pc, n_cr, n_rhs)
        dense_ok, n_saved, n_rhs = _store_samples(kf, d, variational, t, z, f, znew, fnew, h, t_new, t0, t1, ramp,
                                                  p, mode, W, meth, dense_ok, record, save_dt, n_grid, ts, xs,
                                                  n_saved, n_rhs)
        n_cr, n_rhs = _commit_step(kf, d, variational, t_new, z, f, znew, fnew, ramp, p, mode, W, truncated, k_star,
                                   t_cross, rec, n_cr, n_rhs)
        t = t_new
        h_abs = h_next
        n_acc += 1
        if _out_of_bounds(z, n, d, xlim):
            status = ST_DIVERGED
            break

    return status, need_grow, t, h_abs, (n_acc, n_rej, n_rhs, n_cr, n_pc, n_e, n_saved)


@njit(cache=True, nogil=True, error_model="numpy")
def integrate(rhs, jac, dfdV, switch_values, swc, ns, track, speed_positive, z0, d, variational, t0, t1, V0, dVdt,
              v_stop, p, rtol, atol, h0, hmax, max_steps, switching, xlim, record, save_dt, t_tail, method, stop):
    """Integrate z' = f(z; V(t)) from t0 to t1 with DOP853 or RK45 (see the module docstring).

    Parameters (all SI): rhs, jac, dfdV, switch_values the model's kernels (function values of
    the types of ``railhopf.models.kernels``); swc (>= 1,) int64 the component of each surface
    and ns the number of surfaces; track (>= 1,) int64 the tracked components, the lateral
    channel first; speed_positive the model needs V > 0; z0 initial state (length d, or
    d + d*d + d when variational); t0 < t1 [s]; V0 speed at t0 [m/s] and dVdt its rate [m/s^2];
    v_stop > 0 ends the run with SUCCESS/STOP_V_STOP when the ramp speed reaches it (<= 0:
    unused); p packed parameters; rtol, atol tolerances (state part); h0 first step (<= 0:
    automatic); hmax maximum step (<= 0: none); max_steps cap on accepted steps; switching
    locate the switches; xlim (d,) divergence limits on |x_i| (inf: none); record
    REC_NONE/REC_STEPS/REC_GRID; save_dt grid spacing for REC_GRID [s]; t_tail start of the
    window of the tail statistics; method METHOD_DOP853 or METHOD_RK45; stop (>= 1,) int64, read
    before every step (nonzero: end now with ST_INTERRUPTED).

    Returns the fields of :data:`Run`, as a tuple. A state, first derivative or step size that is not finite ends the
    run at once as ST_DIVERGED (at t0 when x0 itself overflows f).
    """
    kf = _bind(rhs, jac, dfdV, switch_values)
    n = z0.shape[0]
    m = d  # components in the error norm and the first-step heuristic
    meth = METHOD_RK45 if method == METHOD_RK45 else METHOD_DOP853
    est_order = 4 if meth == METHOD_RK45 else 7  # of the error estimator (the first-step heuristic)
    nt = track.shape[0]
    status = ST_SUCCESS
    stop_reason = STOP_END_TIME
    n_acc = 0
    n_rej = 0
    n_rhs = 0
    ramp = (V0, dVdt, t0)

    # --- speed ramp: end time from v_stop, guard against V <= 0 ---
    if dVdt != 0.0 and v_stop > 0.0:
        t_v = t0 + (v_stop - V0) / dVdt
        if t_v > t0 and t_v < t1:
            t1 = t_v
            stop_reason = STOP_V_STOP
    bad_speed = False
    if speed_positive:
        bad_speed = V0 <= 0.0 or _speed(t1, V0, dVdt, t0) <= 0.0

    # --- work arrays ---
    z = z0.copy()
    f = np.empty(n)
    znew = np.empty(n)
    fnew = np.empty(n)
    tmp = np.empty(n)
    # the method is told to the event helpers by the stages' row count, not by an argument: one
    # more argument to _locate_switch and _extrema made every DOP853 step ~20 % slower (measured)
    Kst = np.empty((_NST45 + 1 if meth == METHOD_RK45 else _NEXT, n))
    nsw = max(ns, 1)
    mode = ns if switching else 0  # mode-aware evaluation of f and J (see _fz)
    side = np.ones(nsw)
    gw = np.empty(nsw)
    gv = np.empty(nsw)
    gnew = np.empty(nsw)
    # offsets of the surfaces, g_k(x) = x[swc[k]] - gc[k]: from g at x = 0, exactly
    gc = np.zeros(nsw)
    if ns > 0:
        _swv(kf)(np.zeros(n), p, gw)
        for k in range(ns):
            gc[k] = -gw[k]
    ev = Eval(np.empty((d, d)), np.empty(d), np.empty(d), side, gw, swc, gc)
    W = Work(Kst, np.empty((7, n)), tmp, np.empty(max(n, 4)), gv, gnew, np.empty(nsw), ev)
    tail = np.empty((nt, 2))
    for j in range(nt):
        tail[j, TAIL_MAX] = -np.inf
        tail[j, TAIL_MIN] = np.inf
    if t_tail < t0:
        t_tail = t0

    # --- outputs ---
    if record == REC_GRID:
        n_grid = int(math.floor((t1 - t0) / save_dt + 1e-9)) + 1
        cap = n_grid
    elif record == REC_STEPS:
        n_grid = 0
        cap = 1024
    else:
        n_grid = 0
        cap = 1
    ts = np.empty(cap)
    xs = np.empty((cap, d))
    n_saved = 0
    rec = Records(np.empty(64), np.empty(64, dtype=np.int64), np.empty(64, dtype=np.int64), np.empty(64),
                  np.empty((64, d)), np.empty(64), np.empty(64, dtype=np.int64), np.empty(64))
    n_cr = 0
    n_pc = 0
    n_e = 0

    t = t0
    if not (bad_speed or not (t1 > t0)):
        # the side of each surface at the start, before the first f: f is evaluated on the side
        # it remembers (_fz), and a side taken for the wrong one would give a first f of the
        # other mode, which the step control can only absorb with a first step of ~1e-14 s
        if ns > 0:
            _swv(kf)(z, p, gv)
            for k in range(ns):
                side[k] = 1.0 if gv[k] >= 0.0 else -1.0
        _fz(kf, d, variational, z, _speed(t, V0, dVdt, t0), p, f, ev.J, mode, ev.fv, ev.xw, side, gw, swc, gc)
        n_rhs += 1
        # a start exactly on a surface takes the side the flow moves into
        moved = False
        probed = False
        for k in range(ns):
            if gv[k] == 0.0:
                if not probed:  # one probe along f serves every surface the start lies on
                    for i in range(d):
                        tmp[i] = z[i] + 1e-9 * f[i]
                    _swv(kf)(tmp, p, gnew)
                    probed = True
                if gnew[k] < 0.0:
                    side[k] = -1.0
                    moved = True
        if moved:
            _fz(kf, d, variational, z, _speed(t, V0, dVdt, t0), p, f, ev.J, mode, ev.fv, ev.xw, side, gw, swc, gc)
            n_rhs += 1
    if bad_speed or not (t1 > t0) or _out_of_bounds(z, n, d, xlim) or _out_of_bounds(f, n, 0, xlim):
        status = ST_SUCCESS
        if bad_speed:
            status = ST_BAD_SPEED
        elif t1 > t0:
            status = ST_DIVERGED
        stats = np.array([0, 0, n_rhs, 0], dtype=np.int64)
        _tail_update(tail, z, track)
        return (status, stop_reason, t0, z, stats, ts[:0], xs[:0], rec.cross_t[:0], rec.cross_k[:0],
                rec.cross_dir[:0], rec.poinc_t[:0], rec.poinc_x[:0], tail, rec.ext_t[:0], rec.ext_k[:0],
                rec.ext_v[:0])

    hmax_eff = hmax if hmax > 0.0 else np.inf
    if h0 > 0.0:
        h_abs = min(h0, hmax_eff)
    else:
        h_abs = _initial_step(kf, d, variational, t0, z, f, t1, hmax_eff, rtol, atol, V0, dVdt, p, tmp, fnew, ev.J,
                              mode, ev.fv, ev.xw, side, gw, swc, gc, m,
                              est_order)
        n_rhs += 1


    if t_tail <= t0:
        _tail_update(tail, z, track)
    if record != REC_NONE:
        ts[0] = t0
        for i in range(d):
            xs[0, i] = z[i]
        n_saved = 1

    # Output capacity is checked once per step, against the most a step can record (crossings:
    # <= MAX_AIMS aims/switches in the attempt loop + ns without step control + 1 at the commit;
    # one extremum per tracked component, one Poincare point, one stored step). When it runs
    # short, the step loop returns and the arrays are grown here, outside it.
    setup = Setup(t0, t1, rtol, atol, hmax_eff, max_steps, switching, record, save_dt, n_grid, t_tail, meth, m)
    counts = (n_acc, n_rej, n_rhs, n_cr, n_pc, n_e, n_saved)
    while True:
        status, need_grow, t, h_abs, counts = _step_loop(kf, d, variational, ns, track, p, ramp, mode, setup, z, f, znew,
                                                         fnew, W, rec, ts, xs, tail, xlim, stop, t, h_abs, counts)
        if not need_grow:
            break
        rec = Records(_grow1(rec.cross_t, 2 * rec.cross_t.shape[0]), _grow1(rec.cross_k, 2 * rec.cross_k.shape[0]),
                      _grow1(rec.cross_dir, 2 * rec.cross_dir.shape[0]), _grow1(rec.poinc_t, 2 * rec.poinc_t.shape[0]),
                      _grow2(rec.poinc_x, 2 * rec.poinc_x.shape[0]), _grow1(rec.ext_t, 2 * rec.ext_t.shape[0]),
                      _grow1(rec.ext_k, 2 * rec.ext_k.shape[0]), _grow1(rec.ext_v, 2 * rec.ext_v.shape[0]))
        if record == REC_STEPS:
            ts = _grow1(ts, 2 * ts.shape[0])
            xs = _grow2(xs, 2 * xs.shape[0])
    n_acc, n_rej, n_rhs, n_cr, n_pc, n_e, n_saved = counts

    stats = np.array([n_acc, n_rej, n_rhs, n_cr], dtype=np.int64)
    return (status, stop_reason, t, z, stats, ts[:n_saved], xs[:n_saved], rec.cross_t[:n_cr], rec.cross_k[:n_cr],
            rec.cross_dir[:n_cr], rec.poinc_t[:n_pc], rec.poinc_x[:n_pc], tail, rec.ext_t[:n_e], rec.ext_k[:n_e],
            rec.ext_v[:n_e])


@njit(cache=True, nogil=True, error_model="numpy")
def flow(rhs, jac, dfdV, switch_values, swc, ns, track, speed_positive, x0, T, V, p, rtol, atol, h0, hmax, max_steps,
         switching, variational):
    """Flow map of x' = f(x; V) from 0 to exactly T > 0, optionally with its derivatives.

    The model arguments are those of :func:`integrate`; d = x0.shape[0]. Returns the fields of
    :data:`Flow`, as a tuple:
    status an ST_* code; xT (d,) = x(T); Phi (d, d) = dx(T)/dx0 (the monodromy matrix when T is
    the period) and dxdV (d,) = dx(T)/dV when ``variational`` (NaN otherwise); y_max/y_min the
    max/min of the lateral channel track[0] over [0, T] including the endpoints, interior
    extremes located on the dense output, and ``tail`` the same for every tracked component
    (len(track), 2). Divergence means a non-finite state or |x_i| > 1e10.
    """
    d = x0.shape[0]
    n = d + d * d + d if variational else d
    z0 = np.zeros(n)
    for i in range(d):
        z0[i] = x0[i]
    if variational:
        for j in range(d):
            z0[d + j * d + j] = 1.0
    xlim = np.full(d, 1e10)
    res = integrate(rhs, jac, dfdV, switch_values, swc, ns, track, speed_positive, z0, d, variational, 0.0, T, V, 0.0,
                    0.0, p, rtol, atol, h0, hmax, max_steps, switching, xlim, REC_NONE, 0.0, 0.0, METHOD_DOP853,
                    np.zeros(1, np.int64))
    zT = res[3]
    stats = res[4]
    tail = res[12]
    xT = zT[:d].copy()
    Phi = np.full((d, d), np.nan)
    dxdV = np.full(d, np.nan)
    if variational:
        for j in range(d):
            for i in range(d):
                Phi[i, j] = zT[d + j * d + i]
        for i in range(d):
            dxdV[i] = zT[d + d * d + i]
    return (res[0], xT, Phi, dxdV, tail[0, TAIL_MAX], tail[0, TAIL_MIN], stats[0], stats[1], stats[2], stats[3], tail)


__all__ = ["integrate", "flow", "Run", "Flow", "ST_SUCCESS", "ST_DIVERGED", "ST_MAX_STEPS", "ST_STEP_TOO_SMALL",
           "ST_BAD_SPEED", "ST_INTERRUPTED", "STOP_END_TIME", "STOP_V_STOP", "REC_NONE", "REC_STEPS", "REC_GRID"]
