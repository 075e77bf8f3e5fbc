"""Every TOML example of docs/file-format.md loads, round-trips and gives finite modes; the page
names every field the validator accepts."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from vibmodel import config
from vibmodel.config import joint_fields, validation

PAGE = Path(__file__).resolve().parent.parent / "docs" / "file-format.md"
TEXT = PAGE.read_text(encoding="utf-8")
EXAMPLES = re.findall(r"```toml\n(.*?)```", TEXT, flags=re.S)


def test_the_page_has_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("index", range(len(EXAMPLES)))
def test_each_example_loads_and_gives_finite_modes(index):
    platform = config.loads(EXAMPLES[index])
    modes = platform.model().modes()
    p = np.asarray(modes.eigenpulsations)
    assert p.size >= 6 and np.all(np.isfinite(p)) and np.all(p >= 0)
    if index == 0:      # the ideal tripod: three legs with spherical joints hold all six motions
        assert modes.mechanism_dof == 0 and np.all(p > 0)
    assert config.loads(config.dumps(platform)) == platform


def test_the_page_names_every_accepted_field():
    fields = set(validation.TOP_FIELDS) | set(validation.CHAIN_FIELDS) | set(validation.BAR_FIELDS)
    fields |= {f for s in joint_fields.JOINT_FIELDS.values() for f in s}
    fields |= {"mass", "inertia", "centre", "E", "G", "nu", "density", "circle", "tube", "rectangle", "A", "Ix",
               "Iy", "Iz", "y"}
    missing = sorted(f for f in fields if f"`{f}`" not in TEXT and f"`{f} =" not in TEXT)
    assert not missing
