"""``nonlinear_critical_speed``: find hunting attractors at a speed above the linear critical
speed, carry each down in speed as a down-sweep does, and refine where it dies.

Stages (each runs its independent pieces in parallel on a runner of
``railhopf.execution.runners``):

1. *starts* -- every :class:`~railhopf.attractors.options.Start` is simulated at the top speed;
   each start that hunts is a chain of its own (starts on one cycle, at other phases, can land on
   different attractors further down);
2. *down-sweep* -- each chain steps down by ``step_fraction`` times the linear critical speed,
   every speed continuing from the previous speed's final state, until the hunting dies
   (:func:`~railhopf.attractors.persistence.run_speed`); chains that end on one periodic cycle
   (envelope and lean within 1 %) at the same speed are one attractor, refined once;
3. *refinement* -- the lowest hunting of the sweep is carried down a slow ramp (one sweep step
   per sweep observation, :mod:`railhopf.attractors.carry`) until its envelope collapses; then
   constant-speed persistence tests, each started from the ramp's state at its own speed (no
   jump in speed: a long jump can leave the basin of an attractor that a short one keeps -- the
   Cooperrider car dies at 56 m/s after a jump from 58 m/s and hunts there after one from
   57 m/s), cut the bracket [collapse, lowest hunting] into k + 1 parts per round (k = the
   runner's workers shared among the chains: bisection on one worker) down to the resolution.
   Where the hunting persists at the ramp's collapse speed (the ramp fell off early) it is
   carried down again from there. A path that has died above the lowest speed at which
   another path hunts is left (it cannot hold the answer). The non-periodic attractors of the
   refinement get their Lyapunov exponent afterwards, on the path that brackets each chain.

References: Seydel, *Practical Bifurcation and Stability Analysis* (2010), Ch. 2 and 7 (brute
force, attractor following, ghosts of folds); Kuznetsov, *Elements of Applied Bifurcation
Theory* (2004), Ch. 5 (saddle-node of cycles); the survey (2012), Sect. 4; DYTSI's down-sweep
protocol (benchmarks/dytsi_reference.json).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..models.interface import POSITION
from ..models.params import model_of
from ..results import Provenance, Status
from .carry import RampTask, carried_state, carry
from .journal import Journal
from .options import DEFAULT_STARTS, AttractorOptions, Start
from .persistence import DIES, PERSISTS, ClassifyTask, SpeedTask, classify, equilibrium, run_speed
from .result import NonlinearCriticalSpeedResult, row_of

#: chains that end their sweep on periodic cycles agreeing to this fraction of the envelope (and
#: lean) at the same speed are one attractor, refined once
SAME_ATTRACTOR_RTOL = 0.01


@dataclass(frozen=True)
class ChainTask:
    """The down-sweep of one chain (picklable)."""

    params: object
    chain: str
    speeds_ms: tuple
    x0: tuple
    options: AttractorOptions
    #: where each speed's finished test is kept (a chain's sweep is long: a resumed search
    #: takes its finished speeds from there); not part of what the task computes
    journal: Journal | None = None


def follow_chain(task: ChainTask) -> dict:
    """Step down through ``task.speeds_ms`` from ``task.x0`` until the hunting dies.

    Returns {'records': [...], 'hi': lowest persisting speed, 'x_hi', 'lo': the speed where it died
    (None: it persisted at every speed)}.
    """
    x = task.x0
    hi, recs = None, []
    for v in task.speeds_ms:
        st = SpeedTask(task.params, float(v), tuple(x), False, "sweep", task.options, task.chain)
        rec = task.journal.run(run_speed, st) if task.journal is not None else run_speed(st)
        recs.append(rec)
        if rec["verdict"] != PERSISTS:
            return {"records": recs, "hi": hi, "x_hi": x, "lo": float(v)}
        hi, x = float(v), rec["x_final"]
    return {"records": recs, "hi": hi, "x_hi": x, "lo": None}


def _map(runner, fn, tasks, journal: Journal | None = None):
    """fn over tasks on the runner, results in input order; with a journal, the tasks it holds
    are taken from it and every other one is written to it as soon as it finishes."""
    keys = [Journal.key(fn, t) for t in tasks] if journal is not None else [None] * len(tasks)
    out = [journal.get(k) if journal is not None else None for k in keys]
    todo = [i for i, r in enumerate(out) if r is None]
    futures = {runner.submit(fn, tasks[i]): i for i in todo}
    pending = list(futures)
    try:
        while pending:
            done, pending = runner.wait_first(pending)
            if journal is not None:
                for f in done:
                    i = futures[f]
                    out[i] = f.result()
                    journal.put(keys[i], out[i])
        for f, i in futures.items():
            out[i] = f.result()
        return out
    except BaseException:
        for f in futures:
            f.cancel()
        raise


def _check_inputs(params, vmin, vmax, resolution_ms, starts, options):
    model = model_of(params)
    st = model.states[model.lateral_index]
    if st.kind != POSITION:
        raise ParameterError(f"model {model.name!r} has no lateral channel: its lateral state {st.name!r} is a "
                             f"{st.kind!r} state, not a displacement; the attractor search measures hunting as "
                             "max|y - y_eq| of a lateral position (give the model a 'lateral' position state)")
    if not isinstance(options, AttractorOptions):
        raise ParameterError(f"options={options!r} must be an AttractorOptions")
    if isinstance(resolution_ms, bool) or not isinstance(resolution_ms, (int, float)) or not (
            math.isfinite(resolution_ms) and resolution_ms > 0):
        raise ParameterError(f"resolution_ms={resolution_ms!r} is not allowed: the bracket width is a finite number "
                             "> 0 m/s (e.g. 0.1)")
    for name, v in (("vmin", vmin), ("vmax", vmax)):
        if v is not None:
            model.check_speed(v, name)
    if vmin is not None and vmax is not None and not vmin < vmax:
        raise ParameterError(f"vmin={vmin!r} m/s must be below vmax={vmax!r} m/s")
    if isinstance(starts, (str, Start)):
        starts = (starts,)
    starts = tuple(Start.parse(s) for s in starts)
    if not starts:
        raise ParameterError("starts is empty; give at least one, e.g. ('flange',)")
    labels = [s.label for s in starts]
    if len(set(labels)) != len(labels):
        raise ParameterError(f"starts repeat: {labels}; give each asymmetric start its own seed")
    return model, starts


def _same(a: dict, b: dict) -> bool:
    amp = max(a["amplitude_m"], b["amplitude_m"])
    kind = lambda r: "periodic" if r["motion"] in ("periodic",) else r["motion"]  # noqa: E731
    lean_a, lean_b = a.get("lean_m"), b.get("lean_m")
    lean_ok = (lean_a is None or lean_b is None or not (np.isfinite(lean_a) and np.isfinite(lean_b))
               or abs(lean_a - lean_b) <= SAME_ATTRACTOR_RTOL * amp)
    return abs(a["amplitude_m"] - b["amplitude_m"]) <= SAME_ATTRACTOR_RTOL * amp and lean_ok and kind(a) == kind(b)


def nonlinear_critical_speed(params, *, vmin: float | None = None, vmax: float | None = None,
                             resolution_ms: float = 0.1, starts=DEFAULT_STARTS, runner=None,
                             options: AttractorOptions = AttractorOptions(), journal=None) -> NonlinearCriticalSpeedResult:
    """The nonlinear critical speed by following hunting attractors down in speed: the lowest
    speed at which hunting, once started, persists -- periodic, quasi-periodic or chaotic.

    Parameters
    ----------
    params : parameter set of any model with a lateral position channel
    vmin, vmax : float or None
        Speed range [m/s]. ``vmax`` is where the starts are simulated (default
        ``options.vmax_factor`` = 1.05 times the linear critical speed); the down-sweep ends at
        ``vmin`` (default 0.2 times it).
    resolution_ms : float
        Width of the final bracket [m/s] (> 0; default 0.1).
    starts : sequence of Start or str
        The disturbances ('small', 'flange', 'asymmetric' or 'asymmetric:SEED'; default small,
        flange and asymmetric with seed 1). See :class:`~railhopf.attractors.options.Start`.
    runner : None, 'threads', 'processes', 'serial', a Dask address or client, or a runner
        Where the starts, chains and refinement tests run (default: a thread pool over the
        cores; ``railhopf.execution.runners``).
    options : AttractorOptions
    journal : str, path or None
        A folder where every finished test is kept (created if missing). Given the same folder
        again, the same search takes its finished tests from there and computes only the rest:
        an interrupted search resumes where it stopped, with the same result. ``cost`` then
        counts the reused tests' simulated seconds and CPU as they were spent, and
        ``cost['journal']`` says how many tasks were reused and how many computed.

    Returns
    -------
    NonlinearCriticalSpeedResult
        ``nonlinear_critical_speed_ms`` (the middle of the bracket), ``bracket_ms``, the attractor
        table, the fold by continuation where cheap (``fold_check``), ``cost``, ``status``. No
        hunting at the top speed, or hunting down to ``vmin``, is a NOT_FOUND status with nan --
        never a number that was not bracketed.

    Raises
    ------
    ParameterError
        A model whose lateral channel is not a position, resolution_ms <= 0, a speed range
        that is not 0 < vmin < vmax, unknown starts or options.

    Limitations
    -----------
    Brute force sees attractors only, and only those the starts reach. Just below a fold of
    cycles the ghost of the lost cycle keeps the motion near it for a time ~ 1/sqrt(V_fold - V);
    a test that is shorter reads it as persisting, so the bracket can sit below the fold by the
    speed whose ghost outlasts the observation (``observe_windows`` x ``window_s``; measured on
    survey2012 and the Cooperrider car: less than the default resolution, and doubling the
    windows moves the result by less than the resolution).

    Example
    -------
    >>> import railhopf as rh
    >>> from railhopf.attractors import nonlinear_critical_speed
    >>> r = nonlinear_critical_speed(rh.load_preset("survey2012"), resolution_ms=0.01)  # doctest: +SKIP
    >>> round(r.nonlinear_critical_speed_kmh, 1)  # doctest: +SKIP
    156.5
    """
    from ..execution.runners import managed_runner
    from ..linear import critical_speed

    wall0, cpu0 = time.perf_counter(), time.thread_time()
    model, starts = _check_inputs(params, vmin, vmax, resolution_ms, starts, options)
    if journal is not None and not isinstance(journal, Journal):
        journal = Journal(journal)
    nan = float("nan")
    vc = nan
    # the integrator the tests ran with, also where the options leave it to the model's size
    prov = Provenance.of(params, options, vmin_ms=vmin, vmax_ms=vmax, resolution_ms=resolution_ms,
                         starts=[s.to_dict() for s in starts], integrator=options.integrator_for(model))

    def result(status, message, v=nan, bracket=(nan, nan), rows=(), start_rows=(), fold=None, sim=0.0, cpu=0.0,
               n=0, lo_v=None, hi_v=None, describe=None, chains=(), method="attractors"):
        cost = {"wall_s": time.perf_counter() - wall0, "cpu_s": cpu + time.thread_time() - cpu0, "simulated_s": sim,
                "n_tests": n, "runner": describe}
        if journal is not None:
            # counted in this process: a process runner's workers count their chains' tests themselves
            cost["journal"] = {"path": str(journal.path), "reused_tasks": journal.reused,
                               "computed_tasks": journal.computed}
        return NonlinearCriticalSpeedResult(v, tuple(bracket), method, float(resolution_ms), vc,
                                            lo_v if lo_v is not None else nan, hi_v if hi_v is not None else nan,
                                            tuple(rows), tuple(start_rows), fold, cost, status, message, prov,
                                            tuple(chains))

    def no_equilibrium(top):
        return result(Status.NOT_FOUND, f"no equilibrium at vmax={top:g} m/s (Newton did not converge: in a curve, a "
                      "cant deficiency that presses a wheelset into its flange) to start the hunting from: give a "
                      "lower vmax", lo_v=vmin, hi_v=top)

    # checked before the linear critical speed, which costs seconds on a vehicle in a curve
    if vmax is not None and not equilibrium(model, params, float(vmax))[0]:
        return no_equilibrium(float(vmax))
    lin = critical_speed(params)
    vc = lin.critical_speed_ms if lin.status.ok else nan
    if vmax is None and not math.isfinite(vc):
        return result(Status.NOT_FOUND, f"no linear critical speed in {lin.search_range_ms[0]:g}..."
                      f"{lin.search_range_ms[1]:g} m/s ({lin.message}) to place the top speed at: give vmax")
    top = float(vmax) if vmax is not None else options.vmax_factor * vc
    bottom = float(vmin) if vmin is not None else options.vmin_factor * (vc if math.isfinite(vc) else top)
    if not bottom < top:
        raise ParameterError(f"vmin={bottom:g} m/s must be below vmax={top:g} m/s")
    step = options.step_fraction * (vc if math.isfinite(vc) else top)

    # the starts are displacements from the equilibrium at the top speed, in clearances measured
    # from it: in a curve the wheelsets sit off centre, nearer the outer flange
    found, x_top = equilibrium(model, params, top)
    if not found:
        return no_equilibrium(top)
    records_all: list[tuple[str, dict]] = []
    sim_extra: list[tuple[float, float]] = []   # (simulated, CPU) of the ramps
    raised_from = []   # default top speeds at which no start hunted
    with managed_runner(runner, n_tasks=max(len(starts), 2)) as run:
        describe = run.describe() if hasattr(run, "describe") else {"runner": type(run).__name__}
        workers = max(1, int(getattr(run, "workers", 1)))
        while True:
            # 1. the starts at the top speed
            start_recs = _map(run, run_speed, [SpeedTask(params, top, tuple(s.displacement(model, params, x_top)),
                                                         True, "start", options, s.label) for s in starts], journal)
            chains: list[dict] = []
            start_rows = []
            for s, rec in zip(starts, start_recs):
                records_all.append((s.label, rec))
                hunting = rec["verdict"] == PERSISTS and rec["amplitude_m"] > options.hunting_threshold_m
                chain = None
                if hunting:
                    # every hunting start is carried down on its own: starts on one cycle at the top
                    # speed (the same envelope, at another phase) can land on different attractors
                    # where the hunting turns non-periodic (the Cooperrider car below 69 m/s)
                    chain = {"name": s.label, "rep": rec, "starts": [s.label]}
                    chains.append(chain)
                start_rows.append({**s.to_dict(), "speed_ms": top, "hunting": hunting,
                                   "chain": chain["name"] if chain else None,
                                   **{k: rec[k] for k in ("amplitude_m", "motion", "lean_m", "frequency_hz",
                                                          "reason")}})
            # a default top speed can lie below the hunting: in a curve the least stable mode need
            # not be the hunting (the Cooperrider bogie in a 1600 m curve loses stability at 9.5
            # m/s and hunts from 46 m/s); the top is raised until a start hunts, within the
            # speeds the linear analysis searched
            higher = top * options.top_growth
            if chains or vmax is not None or options.top_growth == 1.0 or higher > lin.search_range_ms[1]:
                break
            ok, x_higher = equilibrium(model, params, higher)
            if not ok:
                break
            raised_from.append(top)
            top, x_top = higher, x_higher
        n_steps = max(1, int(math.ceil((top - bottom) / step - 1e-9)))
        sweep_speeds = tuple(max(bottom, top - k * step) for k in range(1, n_steps + 1))
        raised = (f"; started at {top:.6g} m/s: no start hunted at the default top speed"
                  f"{'s' if len(raised_from) > 1 else ''} {', '.join(f'{v:.4g}' for v in raised_from)} m/s"
                  if raised_from else "")
        sim = sum(r["simulated_s"] for _, r in records_all)
        cpu = sum(r["cpu_s"] for _, r in records_all)

        def done(status, message, **kw):
            rows = [row_of(r, c) for c, r in records_all]
            kw.setdefault("n", len(records_all))
            return result(status, message, rows=rows, start_rows=start_rows, sim=sim, cpu=cpu,
                          lo_v=bottom, hi_v=top, describe=describe, **kw)

        if not chains:
            why = "; ".join(f"{s.label}: {r['reason']}" for s, r in zip(starts, start_recs))
            # a vmax at the default multiple of Vc (as the command line passes it) is the default too
            at_default = math.isfinite(vc) and (vmax is None or abs(top - options.vmax_factor * vc) <= 1e-6 * vc)
            hint = ("a higher vmax?" if not at_default else
                    f"the top speed is {options.vmax_factor:g} times the linear critical speed {vc:.6g} m/s, whose "
                    f"mode can oscillate there below the hunting threshold {options.hunting_threshold_m:g} m (in a "
                    "curve: a mode other than the hunting); give a vmax where the vehicle hunts")
            if raised_from:
                hint = (f"raised from {raised_from[0]:.4g} m/s by {options.top_growth:g}x up to {top:.4g} m/s "
                        f"within the linear search's {lin.search_range_ms[1]:g} m/s; give a vmax where the vehicle "
                        "hunts, or a larger hunting threshold")
            return done(Status.NOT_FOUND, f"no hunting at vmax={top:g} m/s from any start ({why}): the range "
                        f"holds no hunting to follow ({hint})")
        # 2. the down-sweep of every chain
        outs = _map(run, follow_chain, [ChainTask(params, c["name"], sweep_speeds, tuple(c["rep"]["x_final"]),
                                                  options, journal) for c in chains], journal)
        for c, out in zip(chains, outs):
            for r in out["records"]:
                records_all.append((c["name"], r))
            hi = out["hi"] if out["hi"] is not None else top
            last = next((r for r in reversed(out["records"]) if r["verdict"] == PERSISTS), c["rep"])
            c.update(hi=hi, x_hi=out["x_hi"] if out["hi"] is not None else c["rep"]["x_final"], lo=out["lo"],
                     lo_tested=True, finished=out["lo"] is None, ramp=None, last=last)
        # chains that end their sweep on one periodic cycle (the same envelope and lean, at the same
        # lowest speed) are one attractor: only the first is refined. Non-periodic ends are kept
        # apart, an envelope does not identify them
        for i, c in enumerate(chains):
            if c["finished"] or c["last"]["motion"] != "periodic":
                continue
            twin = next((d for d in chains[:i] if not d.get("same_as") and d["lo"] == c["lo"] and d["hi"] == c["hi"]
                         and d["last"]["motion"] == "periodic" and _same(d["last"], c["last"])), None)
            if twin is not None:
                c["finished"], c["pruned"], c["same_as"] = True, True, twin["name"]
                twin["starts"].extend(c["starts"])
        # 3. refinement. Only the chains that hunt within one step of the lowest are refined:
        # the nonlinear critical speed is the lowest chain's, and a chain that died a step above
        # it cannot hold it (the car's small cycle near its Hopf point dies at 110 m/s, its
        # large one at 55 m/s)
        if any(c["lo"] is None for c in chains):
            for c in chains:
                c["finished"] = True  # hunting down to vmin: nothing to refine
        else:
            lowest = min(c["hi"] for c in chains)
            for c in chains:
                if c["hi"] > lowest + step * (1 + 1e-9):
                    c["finished"], c["pruned"] = True, True
        # every refined chain is carried down on ramps of different rates, each a path of its own:
        # which attractor a ramp lands on can depend on its rate (the car near 56 m/s), and the
        # hunting that lives lowest is the one asked for
        paths = []
        gallop0 = max(4 * resolution_ms, 0.1 * step)   # first step up from a ramp's collapse
        for c in chains:
            if c["finished"]:
                continue
            for f in options.ramp_rates:
                rate = f * step / options.ramp_s
                paths.append({"chain": c, "name": f"{c['name']}@{rate:.3g}m/s2", "rate": rate, "hi": c["hi"],
                              "x_hi": c["x_hi"], "lo": c["lo"], "lo_tested": True, "ramp": None, "finished": False,
                              "gallop": gallop0})
        for _ in range(400):
            _leave_beaten(paths)
            active = [q for q in paths if not q["finished"]]
            if not active:
                if _cross_examine(run, params, paths, options, bottom, records_all, gallop0, journal) is None:
                    break
                continue
            # 3a. a path without carried states is carried down a ramp from its lowest hunting
            need = [q for q in active if q["ramp"] is None]
            if need:
                ramps = _map(run, carry, [RampTask(params, q["name"], q["hi"], max(bottom, q["hi"] - 2 * step),
                                                   q["rate"], tuple(q["x_hi"]), options) for q in need], journal)
                for q, rp in zip(need, ramps):
                    q["ramp"] = rp
                    sim_extra.append((rp["simulated_s"], rp["cpu_s"]))
                    if rp["speeds_ms"].size == 0:
                        # collapsed in its first window: test from the lowest hunting state
                        rp.update(speeds_ms=np.array([q["hi"]]), states=np.array([q["x_hi"]], float))
                        if q["lo"] is None or q["lo"] >= q["hi"]:
                            q["lo"], q["lo_tested"] = max(bottom, q["hi"] - step), False
                        continue
                    # the ramp's collapse (or its end): the first speed to test at constant speed
                    ext = rp["extinction_ms"]
                    q["lo"], q["lo_tested"] = (ext if ext is not None else float(rp["speeds_ms"][0])), False
            k = max(1, workers // len(active))
            batch = []
            for q in active:
                lo, hi = q["lo"], q["hi"]
                if q["lo_tested"] and hi - lo <= resolution_ms * (1 + 1e-9):
                    q["finished"] = True
                    continue
                if not q["lo_tested"]:
                    # the collapse speed, and (with more workers) the first gallop steps above it
                    speeds = [lo] + [lo + q["gallop"] * 4 ** j for j in range(k - 1) if lo + q["gallop"] * 4 ** j < hi]
                elif k == 1 and q["gallop"] is not None and lo + q["gallop"] < hi - 0.5 * resolution_ms:
                    # hunting usually ends just above the ramp's collapse (the ramp lags behind the
                    # attractor): gallop up from it before bisecting
                    speeds = [lo + q["gallop"]]
                else:
                    speeds = [hi - (hi - lo) * j / (k + 1) for j in range(1, k + 1)]
                for v in speeds:
                    x, _ = carried_state(q["ramp"], v)
                    batch.append((q, SpeedTask(params, float(v), tuple(x), False, "refine", options, q["name"],
                                               classify=False)))
            if not batch:
                continue
            recs = _map(run, run_speed, [t for _, t in batch], journal)
            for q in active:
                mine = sorted([r for (qq, _), r in zip(batch, recs) if qq is q], key=lambda r: -r["speed_ms"])
                if not mine:
                    continue
                galloping = q["lo_tested"] and k == 1 and q["gallop"] is not None
                for r in mine:
                    records_all.append((q["name"], r))
                for r in mine:
                    if r["verdict"] == PERSISTS:
                        q["hi"], q["x_hi"] = r["speed_ms"], r["x_final"]
                        q["gallop"] = None  # bracketed from above: bisect from now on
                    else:
                        q["lo"], q["lo_tested"], q["lo_at_speed"] = r["speed_ms"], True, True
                        break
                if galloping and q["gallop"] is not None:
                    q["gallop"] *= 4
                if q["hi"] <= q["lo"]:
                    # the hunting persists where the ramp's motion collapsed: carry it further down
                    if q["hi"] <= bottom * (1 + 1e-12):
                        q["finished"], q["lo"] = True, None
                    else:
                        q["ramp"], q["gallop"] = None, gallop0
        for c in chains:
            mine = [q for q in paths if q["chain"] is c]
            if not mine:
                continue
            open_paths = [q for q in mine if q["lo"] is None]
            q = min(open_paths or mine, key=lambda q: q["hi"])
            c.update(hi=q["hi"], lo=q["lo"], path=q["name"], examined_by=q.get("examined_by", 0))
        # the refinement's non-periodic attractors get their exponent only on the path that
        # brackets each chain (the attractor table's other refinement rows stay 'non-periodic'):
        # the exponent costs two simulations, and the losing paths' tests were only probes
        kept = {c["path"] for c in chains if c.get("path")}
        todo = [r for name, r in records_all if name in kept and r["mode"] == "refine" and r["verdict"] == PERSISTS
                and r["motion"] == "non-periodic"] if options.lyapunov_for(model) is not None else []
        for r, got in zip(todo, _map(run, classify, [ClassifyTask(params, r["speed_ms"], tuple(r["x_final"]), options)
                                                      for r in todo], journal)):
            r.update(motion=got["motion"], lyapunov_per_s=got["lyapunov_per_s"])
            sim_extra.append((0.0, got["cpu_s"]))
        sim = sum(r["simulated_s"] for _, r in records_all) + sum(t for t, _ in sim_extra)
        cpu = sum(r["cpu_s"] for _, r in records_all) + sum(u for _, u in sim_extra)

        chain_rows = [{"chain": c["name"], "starts": c["starts"], "lowest_hunting_ms": c["hi"],
                       "died_at_ms": c["lo"], "refined": not c.get("pruned", False), "path": c.get("path"),
                       "examined_by_paths": c.get("examined_by", 0), "same_attractor_as": c.get("same_as")}
                      for c in chains]
        chains_kept = [c for c in chains if not c.get("same_as")]
        bracketed = [c for c in chains_kept if c["lo"] is not None]
        open_ = [c for c in chains_kept if c["lo"] is None]
        if open_:
            low = min(open_, key=lambda c: c["hi"])
            return done(Status.NOT_FOUND, f"hunting persists down to vmin={bottom:g} m/s (chain {low['name']}, "
                        f"lowest test {low['hi']:.6g} m/s{raised}): the nonlinear critical speed is below the range; "
                        "give a lower vmin, or a larger hunting threshold if that motion is not the hunting",
                        bracket=(nan, low["hi"]), chains=chain_rows)
        best = min(bracketed, key=lambda c: c["hi"])
        lo, hi = best["lo"], best["hi"]
        v_nl = 0.5 * (lo + hi)
        fold = _fold_check(params, records_all, best, lo, hi, resolution_ms, top, vc, options, model)
        crossed = best.get("examined_by", 0)
        also = (f" and from the hunting state{'s' if crossed > 1 else ''} of {crossed} other path{'s' if crossed > 1 else ''}"
                " there" if crossed else "")
        msg = (f"hunting persists at {hi:.6g} m/s and dies at {lo:.6g} m/s{also} (chain "
               f"{best.get('path', best['name'])}, {len(chains)} hunting start{'s' if len(chains) > 1 else ''} at "
               f"{top:.6g} m/s{raised})")
        msg += _faded(records_all, best.get("path", best["name"]), lo, options.hunting_threshold_m)
        if fold is not None:
            msg += (f"; fold of cycles by continuation {fold['speed_ms']:.6g} m/s "
                    f"({'agrees' if fold['agrees'] else 'does not agree'})" if fold["status"] in ("success",)
                    else f"; fold by continuation: {fold['status']}")
        method = "attractors"
        if fold is not None and fold.get("agrees"):
            # the same hunting by two methods: the fold is located exactly, the attractor bracket
            # only to the resolution
            v_nl, method = fold["speed_ms"], "fold of cycles (continuation), confirmed by attractors"
        return done(Status.SUCCESS, msg, v=v_nl, bracket=(lo, hi), fold=fold, chains=chain_rows, method=method)


def _faded(records_all, path: str, lo: float, threshold: float) -> str:
    """A note for the message when the bracket's death is a motion fading through the hunting
    threshold rather than collapsing: its last envelope still above half the threshold. Then the
    bracket is where the motion's size crosses the threshold, and moves with it."""
    rec = next((r for name, r in reversed(records_all) if name == path and r["speed_ms"] == lo
                and r["verdict"] == DIES), None)
    if rec is None or not rec["envelope_m"] or rec["death_level_m"] > threshold * (1 + 1e-12):
        return ""
    last = rec["envelope_m"][-1]
    if not last >= 0.5 * threshold:
        return ""
    return (f"; there the motion fades through the hunting threshold ({last:.3g} m against {threshold:g} m) "
            "instead of collapsing: the bracket is where its size crosses the threshold, and a larger "
            "threshold asks for larger hunting")


def _leave_beaten(paths) -> None:
    """Finish (``bounded``) every path that has died above the lowest speed at which any path
    hunts: it cannot hold the answer. Only a death in a constant-speed test from the path's own
    ramp counts; one after a sweep's jump in speed may be the jump's (the Cooperrider car's
    4.4 m/s steps below 62 m/s)."""
    best_hi = min((q["hi"] for q in paths), default=math.inf)
    for q in paths:
        if not q["finished"] and q.get("lo_at_speed") and q["lo_tested"] and q["lo"] >= best_hi:
            q["finished"] = q["bounded"] = True


def _cross_examine(run, params, paths, options, bottom, records_all, gallop, journal=None):
    """Test the lowest bracket's lower end from every other path's carried state there.

    Each path's bisection tests the states of its own ramp; where the hunting is non-periodic
    and several attractors coexist (the Cooperrider car at 55-56 m/s) one path's state can die
    where another's lives. The death that ends the search must hold for all of them: every
    other path whose ramp passed that speed still hunting is tested there. Returns the first
    path whose state persists, reopened with its bracket top moved down to that speed (to be
    carried down a new ramp from there, galloping from ``gallop``), or None when every state dies
    (or there is nothing to cross-examine).
    """
    done = [q for q in paths if q["lo"] is not None]
    if not done or any(q["lo"] is None for q in paths):
        return None
    best = min(done, key=lambda q: q["hi"])
    v = best["lo"]
    others = [q for q in paths if q is not best and q["ramp"] is not None and q["ramp"]["speeds_ms"].size
              and q["ramp"]["speeds_ms"][0] <= v + 1e-9 and v not in q.setdefault("examined_at", set())]
    if not others or v <= bottom * (1 + 1e-12):
        return None
    tasks = []
    for q in others:
        q["examined_at"].add(v)
        x, _ = carried_state(q["ramp"], v)
        tasks.append(SpeedTask(params, float(v), tuple(x), False, "refine", options, q["name"], classify=False))
    recs = _map(run, run_speed, tasks, journal)
    revived = None
    for q, r in zip(others, recs):
        records_all.append((q["name"], r))
        if r["verdict"] == PERSISTS and revived is None:
            revived = q
            # its own death (above, or below) is replaced by that of its new ramp
            q.update(hi=r["speed_ms"], x_hi=r["x_final"], lo_at_speed=False, lo_tested=False, ramp=None,
                     gallop=gallop, finished=False, bounded=False)
    if revived is None:
        best["examined_by"] = best.get("examined_by", 0) + len(others)
    return revived


def _fold_check(params, records_all, chain, lo, hi, resolution_ms, top, vc, options, model):
    """The fold of cycles by continuation where the lowest attractor is periodic and cheap."""
    if options.fold_check is False:
        return None
    rows = [r for c, r in records_all if c == chain.get("path", chain["name"]) and r["verdict"] == PERSISTS
            and r["speed_ms"] == hi]
    periodic = bool(rows) and rows[-1]["motion"] == "periodic"
    if options.fold_check == "auto" and not (periodic and model.dim <= options.lyapunov_max_states
                                             and math.isfinite(vc)):
        return None
    from ..continuation import nonlinear_critical_speed as fold_speed

    try:
        fr = fold_speed(params, vmin=0.5 * lo, vmax=max(top, 1.05 * vc) if math.isfinite(vc) else top)
    except ParameterError as exc:
        return {"status": "not_found", "reason": str(exc), "speed_ms": float("nan"), "agrees": False}
    v = float(fr.speed_ms)
    ok = fr.status.ok and math.isfinite(v)
    return {"status": fr.status.code, "reason": fr.reason, "kind": fr.kind, "speed_ms": v, "speed_kmh": v * 3.6,
            "difference_ms": 0.5 * (lo + hi) - v if ok else float("nan"),
            "agrees": bool(ok and lo - resolution_ms <= v <= hi + resolution_ms)}


__all__ = ["nonlinear_critical_speed", "follow_chain", "ChainTask", "SAME_ATTRACTOR_RTOL"]
