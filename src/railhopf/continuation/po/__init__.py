"""Discretisations of periodic orbits: the equations a cycle of the continuation is solved on.

A discretisation is a value (BifurcationKit's ``Shooting(M)``): it holds the problem and the
integrator settings of its flows, maps a cycle z = (x0, T, lam) to its own unknowns, evaluates
its residual and Jacobian there, and gives back the cycle's full-period data (monodromy,
extremes). The one Newton of ``newton.py`` and the one pseudo-arclength loop of ``palc.py`` run
on any of them without knowing which (protocol: :class:`base.Discretisation`):

* :class:`SingleShooting`   one flow over the period (``shooting.py``);
* :class:`MultipleShooting` m flows over T/m each (``multishoot.py``), for cycles whose
  monodromy amplifies errors too much for one flow;
* :class:`HalfPeriod`       the half-period equations of a spatio-temporally symmetric cycle
  (``halfperiod.py``), whose solutions are the symmetric cycles only;
* :class:`Auto`             single shooting that hands a step from a strongly unstable cycle to
  multiple shooting (``ContinuationOptions.shooting='auto'``).

:func:`discretisation` picks the one a branch is followed on from the options and its start.
The equations themselves stay in ``shooting.py``, ``multishoot.py`` and ``halfperiod.py``,
which also serve what is no discretisation (plain flows of a start, a symmetry test).
"""

from .auto import Auto, discretisation
from .base import Discretisation
from .half_period import HalfPeriod, symmetric_corrector
from .multiple import MultipleShooting
from .single import SingleShooting

__all__ = ["Discretisation", "SingleShooting", "MultipleShooting", "HalfPeriod", "Auto", "discretisation",
           "symmetric_corrector"]
