"""Model updating from measured FRFs and natural frequencies (docs/calibration.md).

``calibrate(platform, measured, parameters, …)`` fits platform parameters (the parameter-path grammar of
sweeps and the parametric FMU) by weighted least squares, with exact derivatives (CasADi through the
model build, closed forms through the modal linear algebra), and reports standard errors, 95 %
intervals, correlations and identifiability. Modules: :mod:`.data` (file formats), :mod:`.model` (FRF and
its Jacobian), :mod:`.problem` (residuals, weights), :mod:`.solver` (solve, statistics), :mod:`.update`
(the updated platform file).
"""
from __future__ import annotations

from .data import MeasuredFRF, MeasuredModes, read_frf_csv, read_measured, read_modes_csv, read_uff, write_frf_csv
from .solver import CalibrationResult, Estimate, calibrate
from .update import apply_values, updated_text

__all__ = ["calibrate", "CalibrationResult", "Estimate", "MeasuredFRF", "MeasuredModes", "read_frf_csv",
           "read_measured", "read_modes_csv", "read_uff", "write_frf_csv", "apply_values", "updated_text"]
