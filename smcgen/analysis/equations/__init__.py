"""smcgen equations: symbolic.py (M, C, G in closed form with SymPy)."""

from .symbolic import Equations, derive, simplified, to_latex, to_markdown

__all__ = ["Equations", "derive", "simplified", "to_latex", "to_markdown"]
