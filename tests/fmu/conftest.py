"""Fixtures of the FMU tests."""
from __future__ import annotations

import control
import numpy as np
import pytest
from _fmu_helpers import mechanical_system, units_for

import fmu


@pytest.fixture(scope="session")
def six_dof() -> control.StateSpace:
    return mechanical_system()


@pytest.fixture(scope="session")
def x_start() -> np.ndarray:
    return np.linspace(-1e-3, 2e-3, 12)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory, six_dof, x_start) -> dict[int, str]:
    out = tmp_path_factory.mktemp("fmus")
    return {v: str(fmu.export(six_dof, out / f"six_dof_fmi{v}.fmu", fmi_version=v, start_state=x_start,
                              units=units_for(six_dof), description="6-DOF test model"))
            for v in (2, 3)}
