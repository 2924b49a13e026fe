"""Shared figure conventions of :mod:`uwbloc.plot` (private).

Object-oriented matplotlib only: a function given ``ax`` draws into it; without one it asks
pyplot for a new figure (so notebooks show it inline, with the user's backend) - the library
never selects a backend. Files are written from a :class:`matplotlib.figure.Figure` that
pyplot never sees (:func:`new_figure`, :func:`figure_png`).

Conventions every figure follows: a title, axis labels in words with units in brackets, the
legend outside the data (right of the axes), plain tick labels (no offsets or 1e-1 factors),
a log axis only where the data span more than a decade.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np

from uwbloc._validation import check_int

#: A log axis is used only when the values span more than this ratio.
LOG_SPAN_RATIO = 20.0
DEFAULT_DPI = 120
#: Largest accepted resolution and figure side: a 100-inch figure at 1000 dpi is already a
#: 10^10-pixel image; beyond that is a typing mistake (and an out-of-memory crash in Agg).
MAX_DPI = 1000
MAX_FIGURE_IN = 100.0


def check_has(value: Any, name: str, attributes: Sequence[str], what: str) -> None:
    """``TypeError`` naming ``name`` unless ``value`` has ``attributes`` (duck typing)."""
    if value is None or not all(hasattr(value, a) for a in attributes):
        raise TypeError(f"`{name}` must be {what}, got {type(value).__name__}")


def matplotlib_module() -> Any:
    """Import matplotlib or raise an ImportError that says how to install it."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - matplotlib is a core dependency
        raise ImportError(
            "figures need matplotlib, a dependency of uwbloc: pip install matplotlib"
        ) from exc
    return matplotlib


def new_figure(figsize: tuple[float, float], ncols: int = 1) -> tuple[Any, list[Any]]:
    """A :class:`~matplotlib.figure.Figure` outside pyplot and its ``ncols`` axes."""
    size = np.asarray(figsize, dtype=float) if np.shape(figsize) == (2,) else None
    if size is None or not np.all((size > 0) & (size <= MAX_FIGURE_IN)):
        raise ValueError(
            f"`figsize` must be (width, height) in inches, each in (0, {MAX_FIGURE_IN:g}], "
            f"got {figsize!r}"
        )
    check_int(ncols, "ncols", minimum=1, maximum=100)
    matplotlib_module()
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, list(axes)


def axes_or_new(ax: Any, figsize: tuple[float, float]) -> Any:
    """``ax`` itself, or the axes of a new pyplot figure (the caller's backend) when None."""
    if ax is not None:
        check_has(ax, "ax", ("add_patch", "plot", "figure"), "a matplotlib Axes")
        return ax
    matplotlib_module()
    import matplotlib.pyplot as plt

    _, new = plt.subplots(figsize=figsize, layout="constrained")
    return new


def legend_outside(ax: Any, **kwargs: Any) -> Any:
    """A legend to the right of the axes, off the data (None when nothing is labelled)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    options = {
        "loc": "upper left",
        "bbox_to_anchor": (1.02, 1.0),
        "borderaxespad": 0.0,
        "fontsize": "small",
        "frameon": False,
    }
    return ax.legend(handles, labels, **{**options, **kwargs})


def plain_ticks(ax: Any, axis: str = "both") -> None:
    """Tick labels as plain numbers: no offset or scientific factor on linear axes, and
    ``0.2, 0.5, 1, 2, 5`` rather than ``2x10^-1`` on log axes."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, ScalarFormatter

    plain = FuncFormatter(lambda value, _pos: f"{value:g}")
    targets = {"x": [ax.xaxis], "y": [ax.yaxis], "both": [ax.xaxis, ax.yaxis]}[axis]
    for target in targets:
        if target.get_scale() == "linear":
            formatter = ScalarFormatter(useOffset=False)
            formatter.set_scientific(False)
            target.set_major_formatter(formatter)
        elif target.get_scale() == "log":
            target.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
            target.set_major_formatter(plain)
            target.set_minor_formatter(NullFormatter())


def scale_for(values: Sequence[float] | np.ndarray) -> str:
    """``"log"`` when the positive finite ``values`` span more than a decade, else ``"linear"``."""
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if data.size == 0 or np.any(data <= 0):
        return "linear"
    return "log" if data.max() / data.min() > LOG_SPAN_RATIO else "linear"


def figure_png(figure: Any, *, dpi: int = DEFAULT_DPI) -> bytes:
    """The figure rendered as PNG bytes (nothing written, no backend selected)."""
    check_has(figure, "figure", ("savefig",), "a matplotlib Figure")
    check_int(dpi, "dpi", minimum=1, maximum=MAX_DPI)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()


def words(column: str, labels: dict[str, str]) -> str:
    """An axis label for a column: the table's entry, else the name with its unit in brackets."""
    if column in labels:
        return labels[column]
    for suffix, unit in (("_deg", "deg"), ("_m", "m"), ("_s", "s"), ("_mj", "mJ")):
        if column.endswith(suffix):
            return f"{column[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return column.replace("_", " ")
