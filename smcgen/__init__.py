"""smcgen: robot description to verified, real-time sliding-mode controller."""

from __future__ import annotations

__version__ = "0.1.0"

from .description import Robot, load_description
from .errors import BindingError, BuildError, DescriptionError, SmcgenError

__all__ = [
    "BindingError",
    "BuildError",
    "DescriptionError",
    "Robot",
    "SmcgenError",
    "__version__",
    "load_description",
]
