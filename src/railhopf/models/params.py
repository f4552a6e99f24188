"""Parameter sets of any model: validation, presets, TOML files and ``name=value`` overrides.

Every parameter object (the survey wheelset's ``WheelsetParams`` or the generic
:class:`ModelParams`) offers the same protocol: attribute access by parameter name,
``model``, ``variant``, ``source``, ``provenance``, ``replace(**changes)`` (a validated copy),
``as_dict()`` and ``table()``. A TOML file is

    model = "survey-wheelset"     # optional: the default model
    preset = "survey2012"         # optional base preset of that model
    variant = "gyroscopic"        # optional
    [params]
    Kx = 1.2e6                    # or Kx = { value = 1.2e6, provenance = "measured" }
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Iterable, Mapping

from ..errors import ConfigError, closest
from .interface import check_parameter_value
from .owner import model_of


class ModelParams:
    """Frozen, validated parameter values (SI) of a model without a parameter class of its own."""

    __slots__ = ("_model", "_values", "variant", "source", "provenance")

    def __init__(self, model, values: Mapping[str, float], variant: str | None = None, source: str | None = None,
                 provenance: Mapping[str, str] | None = None):
        specs = {p.name: p for p in model.parameters}
        for k in values:
            if k not in specs:
                raise ConfigError(f"unknown parameter {k!r}{closest(k, specs)}; allowed parameters of model "
                                  f"{model.name!r}: {', '.join(specs)}")
        vals = {}
        for name, spec in specs.items():
            v = values.get(name, spec.default)
            if v is None:
                if spec.optional:
                    vals[name] = None
                    continue
                raise ConfigError(f"model {model.name!r}: parameter {name!r} ({spec.description}, {spec.unit}) is "
                                  "required")
            vals[name] = check_parameter_value(spec, v)
        variant = model.variants[0] if variant is None else variant
        if variant not in model.variants:
            raise ConfigError(f"variant={variant!r} is unknown for model {model.name!r}{closest(str(variant), model.variants)}; "
                              f"allowed: {', '.join(model.variants)}")
        object.__setattr__(self, "_model", model)
        object.__setattr__(self, "_values", vals)
        object.__setattr__(self, "variant", variant)
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "provenance", dict(provenance or {}))
        if model.validate is not None:
            model.validate(self)

    def __getattr__(self, name):
        values = object.__getattribute__(self, "_values")
        if name in values:
            return values[name]
        raise AttributeError(f"model {self._model.name!r} has no parameter {name!r}{closest(name, values)}")

    def __setattr__(self, name, value):
        raise AttributeError("parameters are frozen: use params.replace(name=value)")

    def __eq__(self, other):
        return (isinstance(other, ModelParams) and other._model is self._model and other._values == self._values
                and other.variant == self.variant)

    def __hash__(self):
        return hash((self._model.name, tuple(self._values.items()), self.variant))

    def __repr__(self):
        inner = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"ModelParams({self._model.name}: {inner}, variant={self.variant!r})"

    def __reduce__(self):
        return (_rebuild, (self._model, self._values, self.variant, self.source, self.provenance))

    @property
    def model(self):
        return self._model

    def replace(self, **changes) -> "ModelParams":
        values = dict(self._values)
        variant, source, prov = self.variant, self.source, dict(self.provenance)
        for k, v in changes.items():
            if k == "variant":
                variant = v
            elif k == "source":
                source = v
            elif k == "provenance":
                prov = dict(v)
            elif k in values:
                values[k] = v
                if "provenance" not in changes:
                    prov[k] = "override"
            else:
                allowed = tuple(values)
                raise ConfigError(f"unknown parameter {k!r}{closest(k, allowed)}; allowed parameters of model "
                                  f"{self._model.name!r}: {', '.join(allowed)}")
        return ModelParams(self._model, values, variant, source, prov)

    def with_variant(self, variant: str) -> "ModelParams":
        return self.replace(variant=variant)

    def as_dict(self) -> dict:
        d = dict(self._values)
        d["variant"] = self.variant
        return d

    def table(self) -> list[dict]:
        return [{"name": p.name, "value": self._values[p.name], "unit": p.unit, "description": p.description,
                 "provenance": self.provenance.get(p.name, "default" if p.name not in self.provenance else "user")}
                for p in self._model.parameters]


def _rebuild(model, values, variant, source, provenance):
    return ModelParams(model, values, variant, source, provenance)


def make_params(model, values: Mapping, variant=None, source=None, provenance=None):
    """A parameter object of ``model`` (its own class when it has one)."""
    if model.make_params is not None:
        return model.make_params(dict(values), variant, source, dict(provenance or {}))
    return ModelParams(model, values, variant, source, provenance)


# --- presets, files, overrides ------------------------------------------------------------------
def _resolve_model(model):
    from .registry import DEFAULT_MODEL, get_model

    if model is None:
        return get_model(DEFAULT_MODEL)
    return get_model(model) if isinstance(model, str) else model


def _model_for_preset(name: str):
    """The model that owns preset ``name``: the default model first, else the only model that has it."""
    from .registry import DEFAULT_MODEL, available_models, get_model

    default = get_model(DEFAULT_MODEL)
    if name in default.presets:
        return default
    owners = [get_model(m) for m in available_models() if name in get_model(m).presets]
    return owners[0] if len(owners) == 1 else default


def available_presets(model=None) -> list[str]:
    return sorted(_resolve_model(model).presets)


def load_preset(name: str | None = None, variant: str | None = None, *, model=None):
    """A built-in preset by name (see :func:`available_presets`); ``model`` defaults to the model
    that has it (the survey wheelset for its own presets)."""
    if name is not None and not isinstance(name, str):
        raise ConfigError(f"preset={name!r} is not a preset name; available presets: "
                          f"{', '.join(available_presets(model))}")
    m = _resolve_model(model) if model is not None or name is None else _model_for_preset(name)
    if name is None:
        name = m.default_preset
        if name is None:
            # a model whose parameters all have defaults needs no preset: its defaults are one
            missing = [q.name for q in m.parameters if q.default is None]
            if not missing:
                params = params_from_toml_text("[params]\n", origin=f"the defaults of model {m.name}",
                                               source="defaults", model=m)
                return params.with_variant(variant) if variant else params
            raise ConfigError(f"model {m.name!r} has no default preset and no default for "
                              f"{', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}: give --config FILE or "
                              "--preset NAME")
    if name not in m.presets:
        names = sorted(m.presets)
        raise ConfigError(f"unknown preset {name!r}{closest(name, names)}; available presets of model {m.name!r}: "
                          f"{', '.join(names) or 'none'}")
    params = params_from_toml_text(m.presets[name], origin=f"preset {name}", source=name, model=m)
    return params.with_variant(variant) if variant else params


def load_config(path: str | Path, variant: str | None = None, *, model=None):
    """Parameters from a TOML file (format in the module docstring). Without a base preset every
    parameter without a default must be given."""
    try:
        path = Path(path)
    except TypeError:
        raise ConfigError(f"config={path!r} is not a path to a TOML file") from None
    if path.is_dir():
        raise ConfigError(f"config file {str(path)!r} is a folder, not a TOML file")
    if not path.is_file():
        raise ConfigError(f"config file {str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"config file {str(path)!r} is not a text (UTF-8 TOML) file") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {exc.strerror}") from None
    params = params_from_toml_text(text, origin=str(path), source=str(path), model=model)
    return params.with_variant(variant) if variant else params


def params_from_toml_text(text: str, origin: str = "<string>", source: str | None = None, *, model=None):
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{origin}: malformed TOML: {exc}") from None
    top_allowed = ("model", "preset", "variant", "params", "name", "description")
    for k in data:
        if k not in top_allowed:
            raise ConfigError(f"{origin}: unknown top-level key {k!r}{closest(k, top_allowed)}; allowed: "
                              f"{', '.join(top_allowed)}")
    if "model" in data:
        named = _resolve_model(str(data["model"]))
        if model is not None and _resolve_model(model) is not named:
            raise ConfigError(f"{origin}: the file is for model {named.name!r}, not {_resolve_model(model).name!r}")
        m = named
    else:
        m = _resolve_model(model)
    names = m.parameter_names
    base = load_preset(str(data["preset"]), model=m) if "preset" in data else None
    raw = data.get("params", {})
    if not isinstance(raw, dict):
        raise ConfigError(f"{origin}: [params] must be a table of name = value")
    values, prov = {}, {}
    for k, v in raw.items():
        if k not in names:
            raise ConfigError(f"{origin}: unknown parameter {k!r}{closest(k, names)}; allowed parameters of model "
                              f"{m.name!r}: {', '.join(names)}")
        if isinstance(v, dict):
            if "value" not in v:
                raise ConfigError(f"{origin}: parameter {k!r} is a table without 'value'")
            prov[k] = str(v.get("provenance", "config"))
            v = v["value"]
        else:
            prov[k] = "config" if base is not None else f"{origin}"
        values[k] = v
    variant = data.get("variant", base.variant if base else m.variants[0])
    if base is not None:
        merged = dict(base.provenance)
        merged.update(prov)
        return base.replace(**values, variant=variant, provenance=merged, source=source)
    missing = [p.name for p in m.parameters if p.name not in values and p.default is None and not p.optional]
    if missing:
        raise ConfigError(f"{origin}: missing parameters {', '.join(missing)} (or name a base preset with "
                          "preset = \"...\")")
    return make_params(m, values, variant, source, prov)


def parse_override(text: str, model=None) -> tuple[str, float | None]:
    """Parse one ``name=value`` override (as given to ``--set``)."""
    m = _resolve_model(model)
    names = m.parameter_names
    if "=" not in str(text):
        raise ConfigError(f"override {text!r} is not of the form name=value (e.g. {names[0]}=1.0)")
    name, _, value = str(text).partition("=")
    name, value = name.strip(), value.strip()
    if name not in names:
        raise ConfigError(f"unknown parameter {name!r}{closest(name, names)}; allowed parameters of model "
                          f"{m.name!r}: {', '.join(names)}")
    spec = next(p for p in m.parameters if p.name == name)
    if spec.optional and value.lower() in ("none", "default"):
        return name, None
    try:
        x = float(value)
    except ValueError:
        raise ConfigError(f"override {text!r}: value {value!r} is not a number (e.g. {name}=1.2e6)") from None
    return name, x


def apply_overrides(params, overrides: Iterable[str] | Mapping[str, float]):
    """Apply ``["Kx=1.2e6", ...]`` or ``{"Kx": 1.2e6}`` to ``params``, validating each value."""
    if isinstance(overrides, Mapping):
        changes = dict(overrides)
    else:
        changes = dict(parse_override(o, params.model) for o in overrides)
    return params.replace(**changes) if changes else params


def resolve_params(preset: str | None = None, config: str | Path | None = None,
                   overrides: Iterable[str] | Mapping[str, float] = (), variant: str | None = None, *, model=None):
    """The parameter set a command works on: model, then a preset or a config file, then overrides, then
    the variant. No option at all means the survey wheelset with preset survey2012."""
    if preset is not None and config is not None:
        raise ConfigError("give either a preset or a config file, not both")
    if preset is not None and not str(preset).strip():
        raise ConfigError("preset='' is empty; give a preset name (see 'railhopf params') or leave the option out")
    if config is not None:
        params = load_config(config, model=model)
    else:
        params = load_preset(preset, model=model) if (preset is not None or model is not None) else load_preset()
    params = apply_overrides(params, overrides)
    if variant is not None:
        params = params.with_variant(variant)
    return params


__all__ = ["ModelParams", "make_params", "available_presets", "load_preset", "load_config", "params_from_toml_text",
           "parse_override", "apply_overrides", "resolve_params", "model_of"]
