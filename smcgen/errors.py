"""Typed exceptions. Library code raises these; only the CLI turns them into messages."""

from __future__ import annotations


class SmcgenError(Exception):
    """Base of every error smcgen reports to a user."""


class DescriptionError(SmcgenError):
    """A robot file is wrong: which file, which key, why."""

    def __init__(self, file: str, key: str, reason: str) -> None:
        self.file, self.key, self.reason = file, key, reason
        where = f"{file}: {key}" if key else file
        super().__init__(f"{where}: {reason}")


class DescriptionWarning(UserWarning):
    """A robot file was accepted as given although it is not physical (e.g. a URDF link's inertia).

    Issued with :mod:`warnings` when a file is loaded; the CLI prints each as one line.
    """


class BuildError(SmcgenError):
    """Emission or compilation failed (the previous output is left intact)."""


class BindingError(SmcgenError):
    """A generated folder cannot be loaded as a controller."""


class AnalysisError(SmcgenError):
    """An analysis (check, simulate, robustness, equations) cannot run on this input."""
