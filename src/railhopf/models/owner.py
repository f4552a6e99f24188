"""Which model a parameter object belongs to: the one question every layer above the model
descriptor asks of a parameter set, kept below both the descriptor's checks and the parameter
module so that neither needs the other."""

from __future__ import annotations

from collections.abc import Mapping

from ..errors import ParameterError


def model_of(params):
    """The :class:`~railhopf.models.Model` a parameter object belongs to (clear error otherwise)."""
    m = getattr(type(params), "model", None)
    if m is None or isinstance(params, (str, bytes, Mapping)):
        hint = " (load one with railhopf.load_preset('survey2012'))"
        if isinstance(params, str):
            hint = f" (a string: did you mean railhopf.load_preset({params!r})?)"
        raise ParameterError(f"params={params!r} is not a parameter set of a railhopf model{hint}")
    return params.model


__all__ = ["model_of"]
