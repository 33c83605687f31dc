"""Errors the user can act on: each names the field or column, the value and what was expected."""

from __future__ import annotations


class TruthsimError(Exception):
    """Base class of every error truthsim raises on purpose (bad input, solver failure)."""


class ConfigError(TruthsimError, ValueError):
    """A parameter file, suite file or command-line value is wrong."""


class LogFormatError(TruthsimError, ValueError):
    """A measurement log does not have the documented format."""


class SimulationError(TruthsimError, RuntimeError):
    """The ODE solver failed; the message carries the solver's own message and the time."""
