"""The compiled engines (integrator, linear stability) a model runs on.

Two kinds, chosen by ``Model.engine``:

* ``"generic"``: one engine for every model. The model's kernels arrive as first-class function
  values of fixed types (``railhopf.models.kernels``), so a single compiled integrator serves
  all models and numba's on-disk cache stays valid. The price is an indirect call per stage
  that the compiler cannot inline: for the 4-state wheelset about +30 % on a linear critical
  speed and +20 % on a branch of cycles against a specialised engine, a time simulation about
  the same (docs/benchmarks.md). Any model, also one defined in ``__main__``.
* ``"specialised"``: the engine's source (``compiled/integrator.py``, ``compiled/linear.py``) is
  instantiated once per model with the model's kernels bound as compile-time constants
  (everything between the ``BEGIN/END KERNEL BINDING`` markers is replaced), written to a cache
  directory and imported from there, so the kernels inline and numba caches the result on disk
  like any module. The first use on a machine compiles it (~30-60 s); later processes load it.
  The kernels must be importable (``module.function``).

The cache directory is ``$RAILHOPF_CACHE_DIR``, else ``$XDG_CACHE_HOME/railhopf`` or
``~/.cache/railhopf``; a generated file is named by a hash of its source, so an upgrade of
railhopf or of a model's kernel names makes a new one.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
import tempfile
import threading
import warnings
from pathlib import Path
from types import SimpleNamespace

from numba.core.errors import NumbaExperimentalFeatureWarning

from ..errors import ConfigError

# the generic engine is built on numba's first-class function types, which numba still labels
# experimental on every compile; the feature is what the engine is designed around
warnings.filterwarnings("ignore", message="First-class function type feature is experimental",
                        category=NumbaExperimentalFeatureWarning)

#: ``compile_notice(what)`` is called once per process just before an engine is first compiled on
#: this machine (nothing in numba's on-disk cache yet): the CLI prints a line, the API stays silent
compile_notice = None
_NOTIFIED: set = set()

_TEMPLATES = {"loop": ("railhopf.compiled.integrator", 4), "linear": ("railhopf.compiled.linear", 2)}
_BLOCK = re.compile(r"# BEGIN KERNEL BINDING[^\n]*\n.*?# END KERNEL BINDING\n", re.S)
_ENGINES: dict = {}
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Where specialised engines are written (created if missing; a temporary directory when no
    user cache directory is writable)."""
    env = os.environ.get("RAILHOPF_CACHE_DIR")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "railhopf"
    try:
        base.mkdir(parents=True, exist_ok=True)
        probe = base / ".write-test"
        probe.write_text("")
        probe.unlink()
        return base
    except OSError:
        fallback = Path(tempfile.gettempdir()) / f"railhopf-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
        fallback.mkdir(parents=True, exist_ok=True)
        return fallback


def _kernel_ref(fn, role: str, model_name: str) -> tuple[str, str]:
    py = getattr(fn, "py_func", fn)
    mod, qual = py.__module__, py.__qualname__
    if mod == "__main__" or "<locals>" in qual:
        raise ConfigError(f"model {model_name!r}: its {role} kernel {qual} is not importable (defined in {mod}); a "
                          "specialised engine needs kernels defined at module level of an importable module - use "
                          "engine='generic' for this model")
    return mod, qual


def _specialise(kind: str, model) -> object:
    modname, nk = _TEMPLATES[kind]
    spec = importlib.util.find_spec(modname)
    template = Path(spec.origin).read_text(encoding="utf-8")
    k = model.kernels
    fns = (k.rhs, k.jac, k.dfdV, k.switch_values)[:nk]
    roles = ("rhs", "jac", "dfdV", "switch_values")[:nk]
    refs = [_kernel_ref(f, r, model.name) for f, r in zip(fns, roles)]
    imports = "\n".join(f"from {m} import {q} as _K{i}" for i, (m, q) in enumerate(refs))
    args = ", ".join(roles)
    getters = ("_rhs", "_jac", "_dfdV", "_swv")[:nk]
    extra = ", zero_eq, lim" if kind == "linear" else ""
    binding = (f"# BEGIN KERNEL BINDING (specialised for model {model.name!r})\n{imports}\n\n\n"
               f"@njit(cache=True, inline=\"always\")\ndef _bind({args}{extra}):\n"
               f"    return ({', '.join(['0'] * nk)}{extra})\n")
    for i, g in enumerate(getters):
        binding += f"\n\n@njit(cache=True, inline=\"always\")\ndef {g}(kf):\n    return _K{i}\n"
    binding += "# END KERNEL BINDING\n"
    if not _BLOCK.search(template):
        raise RuntimeError(f"{modname} has no kernel-binding block")  # a packaging error, not user input
    source = _BLOCK.sub(lambda _m: binding, template, count=1)
    digest = hashlib.sha1(source.encode()).hexdigest()[:16]
    safe = re.sub(r"\W", "_", model.name)
    name = f"railhopf_engine_{kind}_{safe}_{digest}"
    path = cache_dir() / f"{name}.py"
    if not path.is_file() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source, encoding="utf-8")
        os.replace(tmp, path)  # atomic: a concurrent process sees the old or the new file, whole
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def needs_compile(dispatcher) -> bool:
    """Whether the first call of a numba dispatcher will compile it: not compiled in this process
    and no valid entry in its on-disk cache (numba checks the source's stamp the same way)."""
    if getattr(dispatcher, "signatures", None):
        return False
    try:
        return not dispatcher._cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 - numba internals: no cache to read means a compile
        return True


def _notice_compile(kind: str, what: str, dispatchers) -> None:
    if compile_notice is None or kind in _NOTIFIED or not any(needs_compile(d) for d in dispatchers):
        return
    _NOTIFIED.add(kind)
    compile_notice(f"compiling {what} (once per machine, about a minute on 2 cores; later runs load it from "
                   "numba's cache)")


def engine(model) -> SimpleNamespace:
    """The compiled engine of ``model``: ``.loop`` (integrate, flow) and ``.linear`` (critical-
    speed kernels), and ``.args`` (the model's part of their argument lists)."""
    key = id(model)
    eng = _ENGINES.get(key)
    if eng is not None and eng.model is model:
        return eng
    with _LOCK:
        eng = _ENGINES.get(key)
        if eng is not None and eng.model is model:
            return eng
        if model.engine == "specialised":
            loop, linear = _specialise("loop", model), _specialise("linear", model)
            ptrs = (0, 0, 0, 0)  # ignored by the bound kernels; plain ints cost nothing to pass
        else:
            from . import integrator as loop
            from . import linear

            ptrs = model.pointers
        if model.engine == "specialised":
            kind, what = f"specialised {model.name}", f"the specialised engine of {model.name}"
        else:
            kind, what = "generic", "the shared engine"
        _notice_compile(kind, what, (loop.integrate, loop.flow, linear.equilibrium_at))
        eng = SimpleNamespace(model=model, loop=loop, linear=linear, pointers=ptrs,
                              args=(*ptrs, model.surface_components, model.n_surfaces, model.tracked,
                                    model.speed_positive))
        _ENGINES[key] = eng
        return eng


__all__ = ["engine", "cache_dir", "needs_compile", "compile_notice"]
