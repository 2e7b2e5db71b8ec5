"""Derivatives of sampled signals and the zero-phase filter applied alike to regressor and output.

q is low-passed by a Butterworth filter of order :data:`ORDER` run forwards and backwards
(scipy.signal.filtfilt: zero phase, the magnitude response squared), then differentiated by
central differences (np.gradient, second order) to qd, qdd (and, through the regressor's
time derivative, qddd). The same filter is then applied to every regressor column and to the
output (parallel filtering, Gautier 1997): a linear filter commutes with the linear model, so
the equation Y pi = tau holds for the filtered signals too, while noise above the cut-off is
removed from both sides alike. Samples within :func:`edge` of either end (the filter's start-up)
are dropped. Logged derivatives (qd, qdd columns) are used instead of differentiated ones.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, filtfilt

ORDER = 4
DEFAULT_CUTOFF = 8.0  # Hz: above the excitation band (harmonics up to 5 x 0.1 .. 1 Hz), below the noise


def lowpass(x: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """x (N, ...) low-passed along axis 0 at cutoff [Hz], zero phase."""
    nyquist = 0.5 / dt
    if cutoff >= nyquist:
        return np.array(x, dtype=float)
    b, a = butter(ORDER, cutoff / nyquist)
    return filtfilt(b, a, x, axis=0, padtype="odd", padlen=min(3 * ORDER * 10, x.shape[0] - 1))


def derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """d x / dt (N, ...) by central differences (one-sided at the ends)."""
    return np.gradient(x, dt, axis=0, edge_order=2)


def edge(dt: float, cutoff: float) -> int:
    """Samples dropped at each end: three periods of the cut-off frequency."""
    return int(np.ceil(3.0 / (cutoff * dt)))
