"""Old names of renamed API, kept for one release: result fields (:func:`renamed`, a read-only
property that warns) and the module names of the subpackage ``railhopf.simulate`` (now
``railhopf.simulation``, so that ``railhopf.simulate`` is the function).

Every old name has an entry in ``sys.modules`` from ``import railhopf`` on, so the import system never
loads an old name itself: that would run a file a second time as another module (with classes of
its own) and set the attribute on the parent, so ``railhopf.simulate`` would become a module again.
Until ``railhopf.simulation`` is imported an entry is a placeholder that imports it on first use;
the package then puts its own module objects under the old names (:func:`alias_simulation`).

``from railhopf.simulate import simulate`` and ``from railhopf.simulate.trajectory import
Trajectory`` keep working; ``import railhopf.simulate.trajectory`` followed by attribute access
through ``railhopf.simulate`` does not, since that attribute is the function.
"""

from __future__ import annotations

import importlib
import sys
import types
import warnings


class renamed(property):
    """``old = renamed("new")`` in a result class: the read-only property ``old`` (the name it is
    bound to) reads attribute ``new``, with a DeprecationWarning."""

    def __init__(self, new: str):
        super().__init__(self._read)
        self.new = new
        self.__doc__ = f"Deprecated: ``{new}``."  # the instance's, not the class docstring

    def __set_name__(self, owner, old: str):
        self.old = old

    def _read(self, obj):
        warnings.warn(f"{type(obj).__name__}.{self.old} is deprecated (removed in the next release): use {self.new}",
                      DeprecationWarning, stacklevel=2)
        return getattr(obj, self.new)


class renamed_method:
    """``old = renamed_method("new")`` in a result class: the method ``old`` (the name it is bound
    to) calls method ``new``, with a DeprecationWarning."""

    def __init__(self, new: str):
        self.new = new
        self.__doc__ = f"Deprecated: ``{new}()``."

    def __set_name__(self, owner, old: str):
        self.old = old

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        new, old = self.new, self.old

        def call(*args, **kwargs):
            warnings.warn(f"{type(obj).__name__}.{old}() is deprecated (removed in the next release): use {new}()",
                          DeprecationWarning, stacklevel=2)
            return getattr(obj, new)(*args, **kwargs)

        return call


#: keys of saved generic results (sweep points, attractor rows, stage and assess records) that
#: were named after the survey wheelset, with their names after the model's channels
RENAMED_KEYS = {
    "max_abs_y_m": "max_abs_lateral_m", "max_abs_psi_rad": "max_abs_yaw_rad", "rms_y_m": "rms_lateral_m",
    "y_max_m": "lateral_max_m", "y_min_m": "lateral_min_m", "flange_clearance_m": "grazing_clearance_m",
    "flange_surface": "grazing_surface", "flange_contact": "grazing_contact", "has_flange": "has_grazing",
    "fold_max_abs_y_m": "fold_max_abs_lateral_m",
}


def with_new_keys(record: dict) -> dict:
    """A saved generic record (read from a file written before the renames, or after) with every
    old key of :data:`RENAMED_KEYS` under its new name; a new key already there wins. Not for the
    survey wheelset's own results (``railhopf.averaging``), whose ``y``/``psi`` names stay."""
    if not any(k in record for k in RENAMED_KEYS):
        return record
    out = {}
    for k, v in record.items():
        new = RENAMED_KEYS.get(k)
        if new is None:
            out[k] = v
        elif new not in record:
            out[new] = v
    return out


OLD = "railhopf.simulate"
NEW = "railhopf.simulation"
SUBMODULES = ("batch", "lyapunov", "measures", "options", "simulation", "trajectory")


def _names():
    return [("", "")] + [(f".{s}", f".{s}") for s in SUBMODULES]


class _Placeholder(types.ModuleType):
    """An old module name before the new package is imported: any attribute imports it."""

    def __init__(self, name: str, target: str):
        super().__init__(name, f"Deprecated alias of {target}.")
        self._target = target
        # the import system reads __spec__ on every import of the name: from here it imports the target
        del self.__spec__

    def __getattr__(self, attr):
        if attr == "_target":
            raise AttributeError(attr)
        return getattr(importlib.import_module(self._target), attr)


def install_placeholders() -> None:
    """Reserve the old names (``import railhopf``; cheap: nothing is imported)."""
    for old, new in _names():
        sys.modules.setdefault(OLD + old, _Placeholder(OLD + old, NEW + new))


def alias_simulation() -> None:
    """The old names point at the modules of ``railhopf.simulation`` (all of them imported)."""
    for old, new in _names():
        sys.modules[OLD + old] = sys.modules[NEW + new]


__all__: list[str] = []
