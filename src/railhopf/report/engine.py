"""The stage engine of a reproduction run: stages, their context, and their on-disk cache.

A *stage* is a function ``fn(ctx) -> dict`` that computes one part of a report (the linear
critical speed, the bifurcation diagram, ...), writes its figures and CSV files through ``ctx``
and returns a JSON-able result dict. Its cache key is the SHA-256 of

* the stage name and the railhopf version,
* a digest of the source of the modules it uses (so a changed kernel recomputes),
* the resolved physical parameters (``params.as_dict()``) when the stage uses them,
* the stage's own grids/options, and
* the keys of the upstream stages whose results it reads.

Results are stored as ``<out>/.cache/<stage>-<key>.json`` with copies of the stage's files in
``<out>/.cache/<stage>-<key>/``; a rerun with the same inputs loads them (and restores any
deleted output file) instead of recomputing. A stage whose upstream result is missing is *not
available*; one that raises is *failed*, with the exception and where it was raised: it never
produces a number, and the claims that need it get the verdict ``not checked``.
"""

from __future__ import annotations

import enum
import hashlib
import importlib
import importlib.util
import json
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from ..io import atomic_write_bytes, write_csv, write_json
from ..results import to_jsonable

CACHE_DIR = ".cache"
CACHE_KEEP = 8  # cached results kept per stage (the most recent), so switching configs back is free
FIG_DIR = "figures"
DATA_DIR = "data"

class StageState(enum.StrEnum):
    """What became of a stage. Not a ``railhopf.results.Status``: that is the numerical outcome
    of a computation (which a stage's result carries inside); this is the bookkeeping of the
    report -- computed now, loaded from the cache, impossible without an upstream stage, or
    raised. A ``StrEnum``, so it is its text in JSON, tables and comparisons."""

    COMPUTED = "computed"
    CACHED = "cached"
    NOT_AVAILABLE = "not available"
    FAILED = "failed"


COMPUTED, CACHED, NOT_AVAILABLE, FAILED = StageState


class StageUnavailable(Exception):
    """Raised by a stage when a module or an upstream result it needs is missing."""


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stage:
    """One step of the reproduction.

    ``code`` are modules whose source is hashed into the key (a package: all its .py files);
    ``depends`` are upstream stages whose results ``fn`` reads from ``ctx.upstream``;
    ``optional`` are upstream stages it uses when they succeeded (their keys enter its key too);
    ``weight`` is its share of the overall progress bar (roughly its run time).
    """

    name: str
    title: str
    fn: Callable[["StageContext"], dict]
    code: tuple[str, ...] = ()
    depends: tuple[str, ...] = ()
    uses_params: bool = True
    weight: float = 1.0
    optional: tuple[str, ...] = ()


@dataclass(frozen=True)
class StageOutcome:
    """What happened to one stage: status, reason, result dict, the files written, the time."""

    name: str
    title: str
    status: StageState
    reason: str
    result: dict
    files: tuple[dict, ...]
    key: str
    seconds: float
    compute_seconds: float = 0.0  # what computing it took (the original run's time for a cache hit)

    @property
    def ok(self) -> bool:
        return self.status in (COMPUTED, CACHED)

    def to_dict(self) -> dict:
        return {
            "stage": self.name,
            "title": self.title,
            "status": self.status,
            "reason": self.reason,
            "cache": "hit" if self.status == CACHED else ("miss" if self.status == COMPUTED else "none"),
            "key": self.key,
            "run_time_s": self.seconds,
            "compute_time_s": self.compute_seconds,
            "files": [f["path"] for f in self.files],
        }


class Progress:
    """Progress sink (no output). The CLI passes a rich implementation; the API stays silent."""

    def start_stage(self, index: int, count: int, stage: Stage) -> None:  # pragma: no cover - interface
        pass

    def update(self, done: float, total: float) -> None:  # pragma: no cover - interface
        pass

    def end_stage(self, outcome: StageOutcome) -> None:  # pragma: no cover - interface
        pass


class StageContext:
    """What a stage sees: parameters, its options, upstream results, and file writers."""

    def __init__(self, stage: Stage, params, options: dict, upstream: dict, out: Path,
                 progress: Progress, runner: Callable[[], Any] | None = None, use_cache: bool = True):
        self._runner = runner
        self.use_cache = use_cache
        self.stage = stage
        self.params = params
        self.options = options
        self.upstream = upstream
        self.out = out
        self.files: list[dict] = []
        self._progress = progress

    def need(self, name: str) -> dict:
        """Result of an upstream stage, or StageUnavailable naming the reason."""
        up = self.upstream.get(name)
        if up is None or not up.ok:
            why = "not run" if up is None else f"{up.status}: {up.reason}"
            raise StageUnavailable(f"needs stage '{name}' ({why})")
        return up.result

    def progress(self, done: float, total: float) -> None:
        self._progress.update(done, total)

    def runner(self):
        """The run's shared runner for simulation chains ('serial' if none was set up): one process
        pool for every stage, so its start-up (and numba's cache load in each worker) is paid once."""
        return self._runner() if self._runner is not None else "serial"

    def work_dir(self) -> Path | None:
        """A folder for the stage's finished pieces of work (``<out>/.cache/work-<stage>``), so that
        a run interrupted inside a long stage resumes there; removed once the stage's result is
        stored. None when the run does not use the cache (every stage recomputed)."""
        if not self.use_cache:
            return None
        w = work_dir(self.out, self.stage.name)
        w.mkdir(parents=True, exist_ok=True)
        return w

    def csv(self, name: str, rows: list[dict], caption: str, fieldnames=None) -> str:
        rel = f"{DATA_DIR}/{name}.csv"
        write_csv(self.out / rel, rows, fieldnames=fieldnames)
        self.files.append({"path": rel, "kind": "csv", "caption": caption})
        return rel

    def json(self, name: str, obj, caption: str) -> str:
        rel = f"{DATA_DIR}/{name}.json"
        write_json(self.out / rel, obj)
        self.files.append({"path": rel, "kind": "json", "caption": caption})
        return rel

    def figure(self, name: str, fig, caption: str, data: str | None = None) -> str:
        """Save a matplotlib figure as PNG (and close it); ``data`` names the CSV behind it."""
        from ..io import save_figure

        rel = f"{FIG_DIR}/{name}.png"
        try:
            save_figure(fig, self.out / rel)
        finally:
            import matplotlib.pyplot as plt

            plt.close(fig)
        self.files.append({"path": rel, "kind": "figure", "caption": caption, "data": data})
        return rel


# ---------------------------------------------------------------------------------------------
def _module_files(modname: str) -> list[Path]:
    spec = importlib.util.find_spec(modname)
    if spec is None or spec.origin is None:
        return []
    origin = Path(spec.origin)
    if spec.submodule_search_locations:  # a package: every .py file below it
        return sorted(p for p in origin.parent.rglob("*.py"))
    return [origin]


def code_digest(modules) -> str:
    """SHA-256 over the source files of ``modules`` (missing modules hash as absent)."""
    h = hashlib.sha256()
    for m in sorted(set(modules)):
        h.update(m.encode())
        try:
            files = _module_files(m)
        except (ImportError, ValueError):
            files = []
        for f in files:
            h.update(str(f.name).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def stage_key(stage: Stage, params, options: dict, upstream_keys: Mapping[str, str]) -> str:
    from .._version import __version__

    payload = {
        "stage": stage.name,
        "railhopf_version": __version__,
        "code": code_digest(stage.code + ("railhopf.report.stages", "railhopf.report.figures")),
        "params": params.as_dict() if stage.uses_params else None,
        "options": to_jsonable(options),
        "upstream": {d: upstream_keys.get(d) for d in stage.depends + stage.optional},
    }
    text = json.dumps(payload, sort_keys=True, allow_nan=False, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cache_paths(out: Path, name: str, key: str) -> tuple[Path, Path]:
    base = out / CACHE_DIR
    return base / f"{name}-{key}.json", base / f"{name}-{key}"


def _load_cached(out: Path, name: str, key: str) -> dict | None:
    """The cached record if it and every file copy exist; restores missing/changed outputs."""
    rec_path, files_dir = _cache_paths(out, name, key)
    if not rec_path.is_file():
        return None
    try:
        rec = json.loads(rec_path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    for f in rec.get("files", []):
        if not f["path"]:
            continue
        src = files_dir / f["path"]
        if not src.is_file():
            return None
        dst = out / f["path"]
        if not dst.is_file() or _sha(dst) != f.get("sha256"):
            atomic_write_bytes(dst, src.read_bytes())
    return rec


def _store_cache(out: Path, name: str, key: str, result: dict, files: list[dict], seconds: float) -> None:
    rec_path, files_dir = _cache_paths(out, name, key)
    recs = []
    for f in files:
        if not f["path"]:  # a figure that could not be drawn: only its note is kept
            recs.append(dict(f))
            continue
        src = out / f["path"]
        dst = files_dir / f["path"]
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        recs.append(dict(f, sha256=_sha(src)))
    write_json(rec_path, {"stage": name, "key": key, "result": result, "files": recs, "seconds": seconds})
    _prune(out / CACHE_DIR, name)


def work_dir(out: Path, name: str) -> Path:
    """Where stage ``name`` keeps its finished pieces of work until its result is stored."""
    return out / CACHE_DIR / f"work-{name}"


def _prune(cache: Path, name: str, keep: int = CACHE_KEEP) -> None:
    """Drop all but the ``keep`` most recent cached results of stage ``name``."""
    recs = sorted(cache.glob(f"{name}-*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in recs[keep:]:
        old.unlink(missing_ok=True)
        shutil.rmtree(old.with_suffix(""), ignore_errors=True)


def run_stage(stage: Stage, params, options: dict, upstream: dict, upstream_keys: dict,
              out: Path, progress: Progress, use_cache: bool = True, runner=None) -> StageOutcome:
    """Run (or load) one stage; a failing computation is an outcome (FAILED, with where it failed),
    never an exception, so that one stage cannot lose the others' results."""
    t0 = time.perf_counter()
    key = stage_key(stage, params, options, upstream_keys)
    for d in stage.depends:
        up = upstream.get(d)
        if up is None or not up.ok:
            why = "not run" if up is None else up.status
            return StageOutcome(stage.name, stage.title, NOT_AVAILABLE, f"needs stage '{d}' ({why})", {}, (), key,
                                time.perf_counter() - t0)
    if use_cache:
        rec = _load_cached(out, stage.name, key)
        if rec is not None:
            files = tuple({k: v for k, v in f.items() if k != "sha256"} for f in rec["files"])
            return StageOutcome(stage.name, stage.title, CACHED, f"cache hit (computed in {rec.get('seconds', 0):.1f} s)",
                                rec["result"], files, key, time.perf_counter() - t0, float(rec.get("seconds", 0.0)))
    ctx = StageContext(stage, params, options, upstream, out, progress, runner, use_cache)
    try:
        result = to_jsonable(stage.fn(ctx))
    except StageUnavailable as exc:
        return StageOutcome(stage.name, stage.title, NOT_AVAILABLE, str(exc), {}, tuple(ctx.files), key,
                            time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - a stage failure is reported, never fatal for the run
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        return StageOutcome(stage.name, stage.title, FAILED, f"{type(exc).__name__}: {exc}{where}", {},
                            tuple(ctx.files), key, time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    _store_cache(out, stage.name, key, result, ctx.files, seconds)
    shutil.rmtree(work_dir(out, stage.name), ignore_errors=True)
    return StageOutcome(stage.name, stage.title, COMPUTED, f"computed in {seconds:.1f} s", result, tuple(ctx.files),
                        key, seconds, seconds)


__all__ = [
    "CACHE_DIR", "CACHE_KEEP", "FIG_DIR", "DATA_DIR", "StageState", "COMPUTED", "CACHED", "NOT_AVAILABLE", "FAILED",
    "StageUnavailable", "Stage", "StageOutcome", "Progress", "StageContext", "code_digest", "stage_key",
    "run_stage",
]
