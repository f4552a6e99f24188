"""Shared test problems and tolerances."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import railhopf as rh


def survey():
    return rh.load_preset("survey2012")


def random_params(rng: np.random.Generator, variant: str = "gyroscopic") -> rh.WheelsetParams:
    """A random valid parameter set around survey2012 (each value scaled by 0.5..2)."""
    base = survey()
    changes = {}
    for name in ("m_w", "I_wx", "I_wy", "I_wz", "a", "b", "R0", "conicity", "f11", "f12", "f22", "f33",
                 "Ky", "Cy", "Kx", "Kr", "delta"):
        changes[name] = getattr(base, name) * float(rng.uniform(0.5, 2.0))
    s = float(rng.uniform(0.5, 2.0))  # one factor for the damper keeps its law monotonic
    for name in ("C1", "C2", "C3", "C4"):
        changes[name] = getattr(base, name) * s
    return base.replace(**changes, variant=variant)


def rhs_python(params: rh.WheelsetParams, V: float, x) -> np.ndarray:
    """The model of docs/model.md written again in plain Python, independently of the kernels."""
    y, yd, psi, psid = x
    P = params
    lam, a, R0, b = P.conicity, P.a, P.R0, P.b
    W = P.W
    G = P.I_wy - P.I_wx if P.variant == "gyroscopic" else 0.0
    xi_y = (1 + R0 * lam / a) * yd - V * psi
    xi_sp = psid + lam * V * y / (a * R0)
    if y > P.delta:
        FT = P.Kr * (y - P.delta)
    elif y < -P.delta:
        FT = P.Kr * (y + P.delta)
    else:
        FT = 0.0
    v = b * psid
    Fd = P.C1 * v + P.C2 * v * abs(v) + P.C3 * v**3 + P.C4 * v**3 * abs(v)
    ydd = (-(2 * P.f11 / V) * xi_y - (2 * P.f12 / V) * xi_sp - W * lam * y / a - 2 * P.Ky * y - 2 * P.Cy * yd - FT) / P.m_w
    psidd = (-G * (lam / a) * (V / R0) * yd - (2 * a * P.f33 * lam / R0) * y - (2 * a * a * P.f33 / V) * psid
             + (2 * P.f12 / V) * xi_y - (2 * P.f22 / V) * xi_sp + W * lam * a * psi - 2 * P.Kx * b * b * psi
             - 2 * b * Fd) / P.I_wz
    return np.array([yd, ydd, psid, psidd])


def engine_of(model_name: str):
    """The compiled engine of a built-in model (tests that call the kernels directly)."""
    from railhopf.compiled.engines import engine

    return engine(rh.get_model(model_name))


def integrate_raw(model_name: str, *rest):
    """``_loop.integrate`` of a model's engine; ``rest`` are the arguments after the model block
    and before the stop flag (never set here)."""
    eng = engine_of(model_name)
    return eng.loop.integrate(*eng.args, *rest, np.zeros(1, np.int64))


def flow_raw(model_name: str, *rest):
    """``_loop.flow`` of a model's engine; ``rest`` are the arguments after the model block."""
    eng = engine_of(model_name)
    return eng.loop.flow(*eng.args, *rest)


def packed(model_name: str, **values) -> np.ndarray:
    """The packed parameter vector of a built-in model's default preset with ``values`` changed."""
    return rh.get_model(model_name).pack(rh.load_preset(model=model_name).replace(**values))


def pack(params) -> np.ndarray:
    """The packed parameter vector of a parameter set (what the kernels read)."""
    return params.model.pack(params)


def hopf_normal_form(omega: float = 1.0, c1: float = 2.0, c2: float = -1.0, d1: float = 0.0) -> np.ndarray:
    """Packed parameters of the Hopf normal form r' = r (mu + c1 r^2 + c2 r^4), theta' = omega + d1 r^2."""
    return packed("hopf-normal-form", omega=omega, c1=c1, c2=c2, d1=d1)


DOCS_MODELS = Path(__file__).resolve().parents[1] / "docs" / "models.md"


def docs_model_example(name: str | None = None) -> str:
    """The one Python example of docs/models.md, as a user copies it. With ``name``: only the
    model's definition (up to its registration; what the page then runs is left out), under that
    model name instead of the page's, so that it can live beside the page's own in one process."""
    (code,) = re.findall(r"```python\n(.*?)```", DOCS_MODELS.read_text(encoding="utf-8"), flags=re.S)
    if name is None:
        return code
    return code[:code.index("rh.register_model(MODEL)")].replace('"smooth-flange-wheelset"', f'"{name}"')

