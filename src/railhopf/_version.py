"""The package version, in a module of its own so that every layer can read it without importing the
package root (which would be an upward import)."""

__version__ = "0.3.0"
