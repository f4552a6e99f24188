"""The built-in vehicles, built from the descriptions shipped in ``vehicles/`` (docs/vehicles.md)."""

from __future__ import annotations

from importlib import resources

from .builder import vehicle_from_text


def _load(file: str, attr: str):
    text = resources.files(__package__).joinpath("vehicles", file).read_text(encoding="utf-8")
    return vehicle_from_text(text, source=f"railhopf/models/vehicle/vehicles/{file}", origin=f"{__name__}:{attr}")


COOPERRIDER_CAR = _load("cooperrider_car.toml", "COOPERRIDER_CAR")
COOPERRIDER_BOGIE = _load("cooperrider_bogie.toml", "COOPERRIDER_BOGIE")
SURVEY_WHEELSET_BLOCKS = _load("survey_wheelset.toml", "SURVEY_WHEELSET_BLOCKS")

__all__ = ["COOPERRIDER_CAR", "COOPERRIDER_BOGIE", "SURVEY_WHEELSET_BLOCKS"]
