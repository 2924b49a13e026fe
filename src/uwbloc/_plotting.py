"""Figures for experiment results (matplotlib, the optional ``plot`` extra)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from uwbloc.experiment_result import ExperimentResult


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "figures need matplotlib: pip install 'uwbloc[plot]' (or pass --no-plot)"
        ) from exc
    return plt


def plot_experiment(result: ExperimentResult, path: str | Path) -> Path:
    """Draw ``result`` by its ``plot_kind`` and save it as a PNG at ``path``."""
    plt = _pyplot()
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    methods = list(dict.fromkeys(r["method"] for r in result.rows if "method" in r))
    if result.plot_kind == "grid":
        fig, axes = plt.subplots(1, len(methods), figsize=(5 * len(methods), 4), squeeze=False)
        px, py = result.parameters
        xs = sorted({r[px] for r in result.rows})
        ys = sorted({r[py] for r in result.rows})
        for ax, method in zip(axes[0], methods, strict=True):
            grid = np.full((len(ys), len(xs)), np.nan)
            for r in result.select(method=method):
                grid[ys.index(r[py]), xs.index(r[px])] = r["mean_error_m"]
            image = ax.imshow(
                np.log10(grid),
                origin="lower",
                extent=(xs[0], xs[-1], ys[0], ys[-1]),
                aspect="auto",
                cmap="viridis",
            )
            ax.set(title=f"{method}: log10 mean error [m]", xlabel=px, ylabel=py)
            fig.colorbar(image, ax=ax)
    elif result.plot_kind == "table" or not result.parameters:
        fig, ax = plt.subplots(figsize=(6, 1 + 0.4 * len(result.rows)))
        ax.axis("off")
        cols = result.columns
        ax.table(
            cellText=[[str(r[c]) for c in cols] for r in result.rows], colLabels=cols, loc="center"
        )
    else:
        (param,) = result.parameters[:1]
        fig, ax = plt.subplots(figsize=(6.5, 4))
        for method in methods:
            rows = sorted(result.select(method=method), key=lambda r: r[param])
            x = np.array([r[param] for r in rows], dtype=float)
            mean = np.array([r["mean_error_m"] for r in rows])
            std = np.array([r["std_error_m"] for r in rows])
            ax.plot(x, mean, marker="o", ms=3, label=method)
            lower = (
                np.maximum(mean - std, mean * 0.05) if result.plot_kind == "logline" else mean - std
            )
            ax.fill_between(x, lower, mean + std, alpha=0.2)
        if result.plot_kind == "logline":
            ax.set_yscale("log")
        ax.set(xlabel=param, ylabel="mean localisation error [m]", title=result.title)
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(target, dpi=120)
    plt.close(fig)
    return target
