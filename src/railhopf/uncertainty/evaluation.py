"""Evaluate the user's ``evaluate(values) -> (value, status)`` on every sample row.

The samples run on the study runners (``railhopf.execution.runners``: serial, threads, processes,
Dask) and go to the same resumable store (``railhopf.execution.store.ResultStore``: one JSON line
per finished sample, written at once) as the parameter studies. Samples are independent, so
instead of ``run_chains`` (whose unit is a chain of dependent points) a sliding window keeps
``2 x workers`` tasks in flight and submits the next one as each finishes; a task is one sample,
or on the process and Dask runners a chunk of up to ``MAX_CHUNK`` samples (one round trip and
one pickled ``evaluate`` per chunk). A run stopped by an exception inside
``evaluate`` (or a kill) keeps every sample already finished; running again with ``resume=True``
on the same folder evaluates only the missing ones and gives the same numbers.

Contract for ``evaluate``
-------------------------
* called with ``{name: float}`` (SI values of the uncertain parameters);
* returns ``(value, status)``; ``status`` is a string (``"success"`` or a failure code) or a
  :class:`railhopf.results.Status`. A sample counts as failed when the status is not
  ``"success"`` or the value is not finite (then its status becomes ``"non_finite"``);
* or ``(value, status, info)`` with ``info`` a small JSON-able dict about how the value was
  computed (e.g. the V_nl samples' ``{"start": "warm"}``): stored with the sample and returned
  in ``SampleEvaluations.infos``;
* an *exception* raised by ``evaluate`` is not a failure status: it stops the run (it is a bug or
  an interruption) after the finished samples have been stored;
* with ``runner="processes"`` or Dask it must be picklable (a module-level function).

The imports of the runners and the store are local (inside the function) on purpose.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

SUCCESS = "success"
NON_FINITE = "non_finite"
#: samples in flight per worker: enough to keep every worker busy, few enough that an
#: interruption loses little and memory stays bounded for large designs
WINDOW_PER_WORKER = 2
#: on the process and Dask runners, samples are sent in chunks of up to this many (one task
#: each): every task pays a round trip and the pickling of ``evaluate`` (~0.5 ms of the parent's
#: CPU per task measured with the V_nl quantity, a fifth of a warm-started V_nl); a chunk is
#: at most 1/8 of a worker's share of the samples, so the work stays balanced
MAX_CHUNK = 64
#: the runners whose tasks cross a process boundary (chunked)
CHUNKED_RUNNERS = ("processes", "dask")


def sample_key(prefix: str, index: int) -> str:
    return f"{prefix}|{int(index)}"


def _run_sample(task):
    """Module-level (picklable) task: (evaluate, key, index, values) -> record."""
    evaluate, key, index, values = task
    out = evaluate(values)
    info = None
    try:
        if isinstance(out, tuple) and len(out) == 3:
            value, status, info = out
        else:
            value, status = out
    except (TypeError, ValueError):
        raise TypeError(f"evaluate must return (value, status) or (value, status, info); returned {out!r} for "
                        f"sample {index}") from None
    if isinstance(status, enum.Enum):
        status = status.value.split(":", 1)[0]
    status = str(status)
    try:
        value = float(value)
    except (TypeError, ValueError):
        value, status = math.nan, (status if status != SUCCESS else NON_FINITE)
    if status == SUCCESS and not math.isfinite(value):
        status = NON_FINITE
    rec = {"key": key, "index": int(index), "values": values, "value": value, "status": status}
    if info is not None:
        rec["info"] = info
    return rec


def _run_chunk(task):
    """Module-level (picklable) task: (evaluate, [(key, index, values), ...]) -> (records, error).
    An exception raised by ``evaluate`` ends the chunk; the records finished before it are
    returned with it (the parent stores them, then raises it)."""
    evaluate, items = task
    out = []
    for key, index, values in items:
        try:
            out.append(_run_sample((evaluate, key, index, values)))
        except Exception as exc:
            return out, exc
    return out, None


def chunk_size(runner_name: str, workers: int, n_tasks: int) -> int:
    """Samples per task: 1 in this process (serial, threads), else up to ``MAX_CHUNK``."""
    if runner_name not in CHUNKED_RUNNERS:
        return 1
    return int(max(1, min(MAX_CHUNK, n_tasks // (8 * max(1, workers)))))


def _window_loop(runner, tasks, store, records, progress, total, done0, fn=None):
    """Run ``tasks`` [(key, task)] with at most ``WINDOW_PER_WORKER * workers`` in flight.

    Each finished record goes to ``store`` and ``records`` at once. On an exception (from
    ``evaluate``, or Ctrl-C), queued tasks are cancelled and every task that had already finished
    successfully is still stored before the exception propagates, so a resumed run loses only
    what was really running. ``fn``: ``_run_sample`` (default, one sample a task) or
    ``_run_chunk`` (a chunk of samples a task).
    """
    fn = fn or _run_sample
    window = max(2, WINDOW_PER_WORKER * int(getattr(runner, "workers", 1) or 1))
    it = iter(tasks)
    in_flight = {}
    done = done0

    def keep(rec):
        nonlocal done
        if store is not None:
            store.append(rec)
        records[rec["key"]] = rec
        done += 1
        if progress:
            progress(done, total)

    def refill():
        while len(in_flight) < window:
            nxt = next(it, None)
            if nxt is None:
                return
            in_flight[runner.submit(fn, nxt[1])] = nxt[0]

    def keep_result(res):
        if fn is not _run_chunk:
            keep(res)
            return
        recs, exc = res
        for rec in recs:
            keep(rec)
        if exc is not None:
            raise exc

    try:
        refill()
        while in_flight:
            finished, _ = runner.wait_first(list(in_flight))
            for fut in finished:
                in_flight.pop(fut)
                keep_result(fut.result())
            refill()
    except BaseException:
        for fut in in_flight:
            fut.cancel()
        for fut in list(in_flight):
            is_done = getattr(fut, "done", None)
            if is_done is None or not is_done() or (hasattr(fut, "cancelled") and fut.cancelled()):
                continue
            try:
                res = fut.result()
            except BaseException:  # that task failed too; only finished successes are kept
                continue
            if fn is _run_chunk:
                for rec in res[0]:
                    keep(rec)
            else:
                keep(res)
        raise


def evaluate_samples(
    evaluate: Callable,
    names,
    x: np.ndarray,
    *,
    runner=None,
    workers: int | None = None,
    store=None,
    manifest: dict | None = None,
    resume: bool = False,
    overwrite: bool = False,
    prefix: str = "sample",
    progress: Callable[[int, int], None] | None = None,
) -> "SampleEvaluations":
    """Evaluate every row of ``x``; return the values and statuses in row order.

    Parameters
    ----------
    evaluate : the user's callable (see the module docstring).
    names : parameter names, one per column of ``x``.
    x : (n, d) physical samples.
    runner : None or 'serial' (this thread, in order), 'threads', 'processes', a Dask address or
        client, or a runner object -- anything ``railhopf.execution.runners.make_runner`` accepts.
    workers : pool size for 'threads' / 'processes'.
    store : None, or a folder for the resumable store (``manifest`` says what is computed;
        ``resume``/``overwrite`` as in ``ResultStore``).
    """
    from ..execution.runners import managed_runner

    x = np.atleast_2d(np.asarray(x, dtype=float))
    names = list(names)
    rows = [{n: float(v) for n, v in zip(names, row)} for row in x]
    keys = [sample_key(prefix, i) for i in range(len(rows))]
    st = None
    if store is not None:
        from ..execution.store import ResultStore

        st = ResultStore(store, manifest or {}, resume=resume, overwrite=overwrite)
    records: dict = {} if st is None else {k: st.records[k] for k in keys if k in st.records}
    n_resumed = len(records)
    todo = [(k, i) for i, k in enumerate(keys) if k not in records]
    scheduler = "serial" if runner is None else runner
    total = len(keys)
    if progress:
        progress(n_resumed, total)
    try:
        with managed_runner(scheduler, workers, n_tasks=max(1, len(todo))) as r:
            described = r.describe() if hasattr(r, "describe") else {"runner": type(r).__name__}
            size = chunk_size(str(described.get("runner")), int(getattr(r, "workers", 1) or 1), len(todo))
            if size == 1:
                tasks = [(k, (evaluate, k, i, rows[i])) for k, i in todo]
                _window_loop(r, tasks, st, records, progress, total, n_resumed)
            else:
                tasks = [(tuple(k for k, _ in todo[j:j + size]),
                          (evaluate, [(k, i, rows[i]) for k, i in todo[j:j + size]]))
                         for j in range(0, len(todo), size)]
                _window_loop(r, tasks, st, records, progress, total, n_resumed, fn=_run_chunk)
                described = {**described, "chunk": size}
    finally:
        if st is not None:
            st.close()
    values = np.empty(total)
    statuses = []
    infos = []
    for i, key in enumerate(keys):
        rec = records[key]
        if rec.get("values", rows[i]) != rows[i]:
            from ..errors import ConfigError

            raise ConfigError(f"stored sample {key} was computed at {rec.get('values')}, not at {rows[i]}; "
                              "the store holds a different design (use another folder or overwrite=True)")
        v = rec.get("value")
        values[i] = math.nan if v is None else float(v)
        statuses.append(str(rec.get("status")))
        infos.append(rec.get("info"))
    return SampleEvaluations(values, tuple(statuses), n_resumed, described, tuple(infos))


@dataclass(frozen=True)
class SampleEvaluations:
    """What :func:`evaluate_samples` returns: per-sample values and statuses (row order), how
    many came from the store of an earlier run, the runner that computed the rest, and each
    sample's info (None when ``evaluate`` returned none)."""

    values: np.ndarray
    statuses: tuple[str, ...]
    n_resumed: int
    runner: dict
    infos: tuple = ()


def ok_mask(values: np.ndarray, statuses) -> np.ndarray:
    """True where a sample succeeded with a finite value."""
    values = np.asarray(values, dtype=float)
    return np.array([s == SUCCESS for s in statuses], dtype=bool) & np.isfinite(values)


def info_counts(infos, key: str) -> dict[str, int]:
    """How many samples have each value of ``info[key]`` (samples without it are not counted)."""
    out: dict[str, int] = {}
    for info in infos:
        if isinstance(info, dict) and key in info:
            v = str(info[key])
            out[v] = out.get(v, 0) + 1
    return dict(sorted(out.items()))


def status_counts(statuses) -> dict[str, int]:
    out: dict[str, int] = {}
    for s in statuses:
        out[s] = out.get(s, 0) + 1
    return dict(sorted(out.items()))


__all__ = [
    "SUCCESS", "NON_FINITE", "WINDOW_PER_WORKER", "MAX_CHUNK", "CHUNKED_RUNNERS", "chunk_size", "sample_key", "evaluate_samples", "SampleEvaluations",
    "ok_mask", "status_counts", "info_counts",
]
