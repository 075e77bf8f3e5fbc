r"""The result of a sweep: eigenpulsations per value, mode order, export and plot."""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .paths import path_unit

if TYPE_CHECKING:
    from matplotlib.axes import Axes

_STYLES = ("-", "--", ":", "-.")
_MARKERS = ("o", "s", "^", "v", "D", "x", "P", "*")


@dataclass(frozen=True)
class Sweep:
    """Eigenpulsations along a parameter sweep (result of :func:`sweep`).

    Attributes
    ----------
    parameter : str
        The (first) parameter path.
    values : ndarray (n_values,)
        Swept values (SI units of the path).
    eigenpulsations : ndarray (n_values, n_modes)
        1/s, descending in every row (as ``modes()``, as the paper plots them); NaN pads rows of a
        structural sweep with fewer modes.
    order : ndarray (n_values, n_modes) of int
        Tracking permutation: ``tracked[i, j] = eigenpulsations[i, order[i, j]]``.
    tracking : str
        ``"sorted"`` (``order`` is the identity) or ``"mac"`` (shape continuity).
    situation, reading, platform_name : str
    factors : dict
        ``{path: factor}``: linked paths receive ``factor × value``.
    label : str
        Axis label of the parameter.
    mac : ndarray (n_values − 1, n_modes) or None
        MAC of each tracked mode between consecutive values (``"mac"`` tracking).
    method : str
        ``"batched"`` or ``"loop"``.
    unit : str
        SI unit of the values (default: the one :func:`~vibmodel.system.paths.path_unit` gives the path).
    """

    parameter: str
    values: np.ndarray
    eigenpulsations: np.ndarray
    order: np.ndarray
    tracking: str = "sorted"
    situation: str = ""
    reading: str = ""
    platform_name: str = ""
    factors: dict = field(default_factory=dict)
    label: str = ""
    mac: np.ndarray | None = None
    method: str = "batched"
    unit: str = ""

    @property
    def n_modes(self) -> int:
        """Number of eigenpulsations per value."""
        return int(self.eigenpulsations.shape[1])

    @property
    def tracked(self) -> np.ndarray:
        """Eigenpulsations re-ordered so that column ``j`` follows one mode (1/s)."""
        return np.take_along_axis(self.eigenpulsations, self.order, axis=1)

    @property
    def frequencies(self) -> np.ndarray:
        """Frequencies ``p / 2π`` (Hz), sorted like :attr:`eigenpulsations`."""
        return self.eigenpulsations / (2 * np.pi)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (metadata and data; NaN written as ``None``)."""
        def lst(a: np.ndarray) -> list[list[float | None]]:
            return [[None if not np.isfinite(x) else float(x) for x in row] for row in a]
        return {
            "parameter": self.parameter,
            "factors": {k: float(v) for k, v in self.factors.items()},
            "label": self.label or self.parameter,
            "values": [float(v) for v in self.values],
            "eigenpulsations": lst(self.eigenpulsations),
            "tracked": lst(self.tracked),
            "order": self.order.tolist(),
            "tracking": self.tracking,
            "min_mac": None if self.mac is None or self.mac.size == 0 else float(np.min(self.mac)),
            "n_values": int(self.values.size),
            "n_modes": self.n_modes,
            "units": {"values": self.unit or path_unit(self.parameter), "eigenpulsations": "1/s"},
            "situation": self.situation,
            "reading": self.reading,
            "platform": self.platform_name,
            "method": self.method,
        }

    def to_csv(self, tracked: bool = False) -> str:
        """CSV text: the parameter value, then ``p1 … pn`` (1/s; sorted, or tracked)."""
        y = self.tracked if tracked else self.eigenpulsations
        buf = io.StringIO()
        head = [self.parameter] + [f"p{j + 1}" for j in range(self.n_modes)]
        buf.write(",".join(head) + "\n")
        for x, row in zip(self.values, y, strict=True):
            buf.write(",".join([repr(float(x))] + ["" if not np.isfinite(v) else repr(float(v)) for v in row]) + "\n")
        return buf.getvalue()

    def plot(self, ax: Axes | None = None, tracked: bool | None = None, logx: bool | None = None,
             logy: bool | None = None, legend: bool = True) -> Axes:
        """Curves coloured by mode index (C0, C1, …), distinct line styles and staggered markers
        so that degenerate (overlapping) curves stay visible; returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        if tracked is None:
            tracked = self.tracking == "mac"
        y = self.tracked if tracked else self.eigenpulsations
        x = self.values
        n_pts = len(x)
        step = max(1, n_pts // 12)
        for j in range(self.n_modes):
            off = (j * step) // max(1, self.n_modes)
            ax.plot(x, y[:, j], color=f"C{j}", linestyle=_STYLES[j % 4], marker=_MARKERS[j % len(_MARKERS)],
                    markevery=(off, step), markersize=4, linewidth=1.4,
                    label=(f"mode {j + 1}" if tracked else f"p{j + 1}"))
        pos = np.all(x > 0)
        if logx if logx is not None else (pos and x.max() / x.min() >= 20):
            ax.set_xscale("log")
        yy = y[np.isfinite(y) & (y > 0)]
        if logy if logy is not None else (yy.size and yy.max() / yy.min() >= 20):
            ax.set_yscale("log")
        ax.set_xlabel(self.label or self.parameter)
        ax.set_ylabel("eigenpulsation p (1/s)")
        ax.grid(True, which="both", alpha=0.3)
        if legend:
            ax.legend(fontsize="small")
        return ax


