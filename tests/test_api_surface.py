"""Meta-tests of the public API (python-control's two): every public module declares __all__,
every name in it exists, and a misspelt keyword of a public entry point raises."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import railhopf as rh


def _public_modules():
    for info in pkgutil.walk_packages(rh.__path__, "railhopf."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        yield info.name


@pytest.mark.parametrize("name", sorted(_public_modules()))
def test_public_module_declares_all_and_every_name_exists(name):
    mod = importlib.import_module(name)
    assert hasattr(mod, "__all__"), f"{name} has no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ names {missing}, which it does not define"


@pytest.mark.parametrize("call", [
    lambda: rh.critical_speed(rh.load_preset(), vmaxx=100.0),
    lambda: rh.load_preset("survey2012", varient="gyroscopic"),
    lambda: rh.simulate(rh.load_preset(), 40.0, (0.01, 0, 0, 0), 1.0, optoins=None),
])
def test_a_misspelt_keyword_raises(call):
    with pytest.raises(TypeError, match="unexpected keyword"):
        call()
