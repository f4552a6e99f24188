"""The compiled layer: the numba kernels every engine runs on, and the choice of engine per model.

* ``integrator`` — the DOP853 loop with exact switching, dense output, extrema and the
  variational equations (``integrate``, ``flow``); ``tableaux`` its coefficients;
* ``linear`` — the Jacobian at the equilibrium, spectral abscissa and critical-speed search;
* ``linalg`` — small dense solves for the continuation's Newton corrector;
* ``engines`` — which compiled engine a model runs on (generic, or specialised per model).

Nothing here imports a layer above it (models, simulation, continuation, studies, CLI): the
kernels take float64 arrays and the model's compiled functions, and return plain tuples.
"""

__all__: list = []
