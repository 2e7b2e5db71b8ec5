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


class SimulationError(SmcgenError):
    """The closed loop could not be simulated (non-finite command, integrator failure)."""


class BatchError(SmcgenError):
    """The batch could not be set up (shapes, unknown names, a folder without a plant)."""


class ReferenceFileError(SmcgenError):
    """A reference file is wrong: which file, where (row, column), why."""

    def __init__(self, file: str, where: str, reason: str) -> None:
        self.file, self.where, self.reason = file, where, reason
        super().__init__(f"{file}: {where}: {reason}" if where else f"{file}: {reason}")


class LogError(SmcgenError):
    """A measurement log is wrong or does not support what was asked: which file, where (row, column), why."""

    def __init__(self, file: str, where: str, reason: str) -> None:
        self.file, self.where, self.reason = file, where, reason
        super().__init__(f"{file}: {where}: {reason}" if where else f"{file}: {reason}")


class IdentificationError(SmcgenError):
    """Identification cannot give what was asked (rank deficient data, an unobservable scale)."""
