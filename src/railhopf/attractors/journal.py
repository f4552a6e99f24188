"""A journal of the attractor search's finished tests, so that an interrupted search resumes.

The search is deterministic: the same parameters, options and railhopf version ask for the same
tests (speed, start state, mode) in the same order, whatever the runner. Each finished task's
result is written to the journal folder as one file named by a digest of what the task computes
(the function, every field of the task, the railhopf version); a search given the same folder
again takes a task's result from there instead of computing it. A search stopped by Ctrl-C, a
killed process or a lost machine so loses only the tests that were running.

The files are Python pickles: a journal is a cache of this machine's own work, not an exchange
format; it is read only by the search that wrote it (the version is in every key).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
import tempfile
from pathlib import Path

from .._version import __version__
from ..errors import ParameterError


class Journal:
    """The finished tasks of one search, stored under ``path`` (created if missing).

    ``reused`` and ``computed`` count the tasks taken from the journal and those run and
    written to it by this process.
    """

    def __init__(self, path):
        if not str(path).strip():
            raise ParameterError("journal='': give a folder for the search's finished tests (an empty path would "
                                 "be the current folder)")
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ParameterError(f"journal={str(path)!r} is a file, not a folder; give a folder for the search's "
                                 "finished tests")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            # found unwritable now rather than at the first finished test
            tempfile.TemporaryFile(dir=self.path).close()
        except OSError as exc:
            raise ParameterError(f"journal={str(path)!r}: cannot create or write that folder ({exc.strerror}); give a "
                                 "writable folder for the search's finished tests") from None
        self.reused = 0
        self.computed = 0
        self._worker = False

    def __getstate__(self):
        # a worker process writes its own chain's tests; the counts stay with the caller's copy
        return {"path": self.path}

    def __setstate__(self, state):
        self.path = state["path"]
        self.reused = self.computed = 0
        # a worker on another machine (Dask) may not see the folder: it computes without storing
        self._worker = True

    @staticmethod
    def key(fn, task) -> str:
        """The digest of what ``fn(task)`` computes; a task's ``journal`` field is not part of it."""
        if dataclasses.is_dataclass(task) and any(f.name == "journal" for f in dataclasses.fields(task)):
            task = dataclasses.replace(task, journal=None)
        blob = pickle.dumps((__version__, f"{fn.__module__}.{fn.__qualname__}", task), protocol=4)
        return hashlib.sha256(blob).hexdigest()

    def get(self, key: str):
        """The stored result of ``key``, or None (also for a file that cannot be read: a write
        that was cut off is computed again)."""
        f = self.path / f"{key}.pkl"
        try:
            with open(f, "rb") as fh:
                value = pickle.load(fh)
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ValueError):
            return None
        self.reused += 1
        return value

    def put(self, key: str, value) -> None:
        """Store a result atomically: a reader sees the whole file or none."""
        try:
            fd, tmp = tempfile.mkstemp(dir=self.path, prefix=".tmp-", suffix=".pkl")
        except OSError:
            if self._worker:   # not this worker's folder: the caller stores the chain's result
                return
            raise
        try:
            with os.fdopen(fd, "wb") as fh:
                pickle.dump(value, fh, protocol=4)
            os.replace(tmp, self.path / f"{key}.pkl")
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self.computed += 1

    def run(self, fn, task):
        """``fn(task)``, from the journal if it holds it, else computed and stored."""
        k = self.key(fn, task)
        got = self.get(k)
        if got is not None:
            return got
        value = fn(task)
        self.put(k, value)
        return value


__all__ = ["Journal"]
