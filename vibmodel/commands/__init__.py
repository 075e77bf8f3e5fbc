"""Sub-commands of the ``vibmodel`` CLI: the one table :data:`COMMANDS`.

Adding a command is one entry here: its name, the function that adds its parser (``"module:function"``
in this package, called as ``function(subparsers)``, normally through
:func:`vibmodel.commands.common.add_command`), and the one-line summary shown by ``vibmodel --help``.
The CLI imports a command's module only when that command runs (or its own ``--help`` is asked), so
this module imports nothing but the standard library: the top-level ``--help`` is built from it alone.
"""
from __future__ import annotations

from typing import NamedTuple


class Command(NamedTuple):
    """One sub-command of the CLI (a named tuple: immutable, and cheaper to import than a dataclass).

    Attributes
    ----------
    name : str
        The word typed after ``vibmodel``.
    target : str
        ``"module:function"`` in :mod:`vibmodel.commands`; ``function(subparsers)`` adds the parser.
    summary : str
        One line: what the command does (``vibmodel --help`` and the first line of ``vibmodel NAME --help``).
    """

    name: str
    target: str
    summary: str


#: every sub-command, in the order of ``vibmodel --help``
COMMANDS: tuple[Command, ...] = (
    Command("paper-config", "core:register_paper_config",
            "write the paper's platform (Section 6, Appendix B) as a platform file"),
    Command("hexapod-config", "core:register_hexapod_config",
            "write a 6-6 Gough–Stewart hexapod (UPS or SPS legs) as a platform file"),
    Command("modes", "core:register_modes",
            "eigenpulsations (1/s), frequencies (Hz), mode shapes and decoupled blocks"),
    Command("static", "core:register_static",
            "static displacement, chain wrenches and joint motions under a wrench at O"),
    Command("frf", "transfer:register_frf",
            "frequency response of one input → output pair (dB, phase; CSV, JSON, PNG), joint dampers included"),
    Command("transmissibility", "transfer:register_transmissibility",
            "base → platform transmissibility T(ω) (CSV, JSON, PNG with the strut modes marked)"),
    Command("fmu", "fmu_cmd:register_fmu",
            "export the platform as a validated FMU (co-simulation + model exchange, FMI 2 or 3)"),
    Command("simulate", "fmu_cmd:register_simulate",
            "co-simulate an FMU in fmpy under the paper's harmonic loads (eq. 29)"),
    Command("sweep", "sweep:register",
            "eigenpulsations against a parameter; regenerate the paper's Figures 7-10"),
    Command("response", "response:register",
            "closed-form forced response to the paper's harmonic loads (eq. 29), from rest"),
    Command("report", "report:register",
            "self-contained HTML report: modes, mode shapes, resonances, Bode, responses, beating"),
    Command("damp", "damp:register",
            "design an active-damping controller (CasADi/IPOPT), verify it and write its report"),
    Command("ssp", "ssp_cmd:register",
            "write plant + active-damping controller as an SSP 1.0 archive (two FMI 2 FMUs, their connections, "
            "the design's parameter set)"),
    Command("calibrate", "calibrate:register",
            "update platform parameters from measured FRFs / natural frequencies, with confidence intervals"),
    Command("demo", "demo:register",
            "the main job: reproduce the paper, build and simulate the FMU, write the report"),
)

#: name → command
BY_NAME = {c.name: c for c in COMMANDS}
