"""Kept for code written against it: the engines now live in :mod:`railhopf.compiled.engines`."""

from .compiled.engines import cache_dir, engine, needs_compile  # noqa: F401

__all__ = ["engine", "cache_dir", "needs_compile"]
