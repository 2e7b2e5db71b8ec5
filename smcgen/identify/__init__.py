"""Identification from logged data (docs/equations.md §7): excitation, regressor, fit, report.

- :mod:`.regressor`: the rigid-body regressor tau = Y(q, qd, qdd) pi by CasADi AD of the
  recursive model, and the base parameters (QR with column pivoting);
- :mod:`.filter`: the zero-phase low-pass filter and the derivatives of sampled signals;
- :mod:`.fit`: weighted least squares with standard deviations, identifiability, the physically
  consistent per-body values closest to the file's;
- :mod:`.excite`: the Fourier excitation that minimises the base regressor's condition number;
- :mod:`.report`: the table, JSON and figures.

The actuator kinds give their own identification equations (smcgen.actuators, ActuatorKind.ident_*).
"""

# The groups `--groups` chooses from; here, not in fit.py, so the command line can offer them
# without importing SciPy (every smcgen command pays for what the CLI imports).
GROUPS = ("rigid", "friction", "actuators")
