"""The survey reproduction: ``reproduce`` runs every stage (cached), checks the survey's claims and
writes figures, CSV data, ``summary.json`` and a self-contained ``report.html``.

>>> from railhopf.report import reproduce, ReproduceOptions          # doctest: +SKIP
>>> res = reproduce(load_preset("survey2012"), "results", options=ReproduceOptions(quick=True))
>>> res.key_numbers["linear_critical_speed_kmh"]                    # doctest: +SKIP
"""

from .claims import VERDICTS, Claim, check_claims, check_consistency, claim_counts, clearance_verdict, key_numbers
from .engine import CACHED, COMPUTED, FAILED, NOT_AVAILABLE, Progress, Stage, StageOutcome
from .reproduce import ReproduceOptions, ReproduceResult, reproduce, software_versions

__all__ = [
    "VERDICTS", "Claim", "check_claims", "check_consistency", "claim_counts", "clearance_verdict", "key_numbers",
    "CACHED", "COMPUTED", "FAILED",
    "NOT_AVAILABLE", "Progress", "ReproduceOptions", "ReproduceResult", "Stage", "StageOutcome", "reproduce",
    "software_versions",
]
