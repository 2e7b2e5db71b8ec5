"""Description stage: robot files to validated, frozen data."""

from .load import load_description, parse
from .schema import Robot

__all__ = ["Robot", "load_description", "parse"]
