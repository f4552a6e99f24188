"""The model registry: built-in models, user models registered at run time, and installed packages.

A model is found by name (``"survey-wheelset"``), by reference ``"package.module:ATTRIBUTE"``
(imported on demand, so that a worker process can rebuild a user's model), or through the entry
point group ``railhopf.models`` of an installed package (``name = "package.module:ATTRIBUTE"``).
"""

from __future__ import annotations

import copyreg
import hashlib
import importlib
import inspect
import os
import sys
from pathlib import Path

from ..errors import ConfigError, ParameterError, closest
from .interface import Model

DEFAULT_MODEL = "survey-wheelset"
ENTRY_POINT_GROUP = "railhopf.models"

_MODELS: dict = {}
_BUILTINS = {
    "survey-wheelset": "railhopf.models.wheelset:MODEL",
    "hopf-normal-form": "railhopf.models.reference:HOPF_NORMAL_FORM",
    "van-der-pol": "railhopf.models.reference:VAN_DER_POL",
    "linear": "railhopf.models.reference:LINEAR",
    "cooperrider-car": "railhopf.models.vehicle.builtin:COOPERRIDER_CAR",
    "cooperrider-bogie": "railhopf.models.vehicle.builtin:COOPERRIDER_BOGIE",
    "survey-wheelset-blocks": "railhopf.models.vehicle.builtin:SURVEY_WHEELSET_BLOCKS",
    "cycle-pitchfork": "railhopf.models.reference:CYCLE_PITCHFORK",
    "cycle-period-doubling": "railhopf.models.reference:CYCLE_PERIOD_DOUBLING",
    "cycle-torus": "railhopf.models.reference:CYCLE_TORUS",
    "rossler": "railhopf.models.reference:ROSSLER",
}
_entry_points_loaded = False


def register_model(model, *, replace: bool = False, origin: str | None = None):
    """Make ``model`` available by its name to every engine and to ``--model NAME``.

    ``origin`` ("package.module:ATTRIBUTE") lets worker processes import the model; by default
    it is found from the caller's module when the model is bound to a module-level name there.
    Returns the model.
    """
    if not isinstance(model, Model):
        raise ConfigError(f"register_model needs a railhopf.models.Model, not {type(model).__name__}")
    name = model.name
    existing = _MODELS.get(name)
    if existing is not None and existing is not model and not replace:
        raise ConfigError(f"a model named {name!r} is already registered; pass replace=True to replace it")
    if origin is None and model.origin is None:
        frame = inspect.currentframe().f_back
        mod = frame.f_globals.get("__name__")
        attr = next((k for k, v in frame.f_globals.items() if v is model), None)
        if mod and attr and mod != "__main__":
            origin = f"{mod}:{attr}"
    if origin is not None and model.origin is None:
        object.__setattr__(model, "origin", origin)
    _MODELS[name] = model
    return model


def _import_module(mod: str):
    """Import ``mod``; like ``python -m`` (and uvicorn's ``module:app``), a module in the current
    directory is found too, so that ``--model mymodel:MODEL`` works from the folder of mymodel.py."""
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        if exc.name != mod.split(".")[0] or cwd in sys.path or "" in sys.path:
            raise
        sys.path.insert(0, cwd)
        return importlib.import_module(mod)


def _import_file(path: str):
    """The module of a Python file given by its path (``--model models/my_wheelset.py:MODEL``),
    imported once per resolved path under a name of its own."""
    import importlib.util

    where = Path(path).expanduser().resolve()
    if not where.is_file():
        raise ImportError(f"no file {path!r}")
    name = "railhopf_user_" + hashlib.sha1(str(where).encode()).hexdigest()[:12] + "_" + where.stem
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, where)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def _import_ref(ref: str):
    mod, _, attr = ref.partition(":")
    try:
        obj = getattr(_import_file(mod) if mod.endswith(".py") else _import_module(mod), attr)
    except ImportError as exc:
        raise ConfigError(f"model {ref!r}: module {mod!r} cannot be imported ({exc})") from None
    except AttributeError:
        raise ConfigError(f"model {ref!r}: module {mod!r} has no attribute {attr!r}") from None
    if not isinstance(obj, Model):
        raise ConfigError(f"model {ref!r} is a {type(obj).__name__}, not a railhopf.models.Model")
    if mod.endswith(".py"):
        # worker processes import it by the same absolute path (the module's own name is ours)
        object.__setattr__(obj, "origin", f"{Path(mod).expanduser().resolve()}:{attr}")
    elif obj.origin is None:
        object.__setattr__(obj, "origin", ref)
    return obj


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in _MODELS and ep.name not in _BUILTINS:
            _BUILTINS[ep.name] = ep.value


def get_model(name):
    """The model called ``name`` (or referenced as ``"module:ATTRIBUTE"``, or given itself)."""
    if isinstance(name, Model):
        return name
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"model={name!r} is not a model name; available models: {', '.join(available_models())}")
    if name in _MODELS:
        return _MODELS[name]
    if name in _BUILTINS:
        model = _import_ref(_BUILTINS[name])
        _MODELS.setdefault(model.name, model)
        return model
    if name.endswith(".toml"):
        return _vehicle_file(name)
    if ":" in name:
        model = _import_ref(name)
        _MODELS.setdefault(model.name, model)
        return model
    _load_entry_points()
    if name in _BUILTINS:
        return get_model(name)
    names = available_models()
    raise ConfigError(f"unknown model {name!r}{closest(name, names)}; available models: {', '.join(names)} "
                      "(or give a user model as package.module:ATTRIBUTE or path/to/file.py:ATTRIBUTE)")


def _vehicle_file(path: str):
    """A vehicle description file (docs/vehicles.md), built once per process and path."""
    from .vehicle.builder import vehicle_from_toml

    key = os.path.abspath(path)
    if key in _FILES:
        return _FILES[key]
    if not os.path.isfile(key):
        raise ConfigError(f"model {path!r}: no such vehicle description file")
    model = vehicle_from_toml(key, origin=key)
    existing = _MODELS.get(model.name)
    if existing is not None and existing.origin != key:
        raise ConfigError(f"vehicle {path!r} is named {model.name!r}, the name of another model; rename it in the file")
    _MODELS[model.name] = _FILES[key] = model
    return model


_FILES: dict = {}


def available_models() -> list[str]:
    _load_entry_points()
    return sorted(set(_BUILTINS) | set(_MODELS))


def models_with(capability: str) -> list[str]:
    return [n for n in available_models() if capability in get_model(n).capabilities]


def require(model, capability: str, what: str) -> None:
    """Raise a clear error, naming the models that have it, when ``model`` lacks an optional
    capability (``"averaging"``, ...)."""
    if capability not in model.capabilities:
        having = models_with(capability)
        raise ParameterError(f"{what} is implemented for {', '.join(having) or 'no model'}, not for model "
                             f"{model.name!r}")


def _reduce_model(model):
    # a model travels to a worker process by name or reference and is rebuilt there by the
    # registry, never by value: its kernels are compiled functions
    return (get_model, (model.origin or model.name,))


copyreg.pickle(Model, _reduce_model)

__all__ = ["DEFAULT_MODEL", "ENTRY_POINT_GROUP", "register_model", "get_model", "available_models", "models_with", "require"]
