"""Learning curves: the mean return over experiments with a 95 % bootstrap band."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mlac.app.stats import bootstrap_band

DO_NOTHING_RETURN = -4934.8  # 100 steps hanging down at rest: 100 * -5 pi^2


def learning_curve(
    curves: dict[str, np.ndarray],
    path: str | Path,
    title: str = "",
    x_scale: float = 1.0,
    x_label: str = "episode",
    yardsticks: dict[str, float] | None = None,
    styles: dict[str, dict] | None = None,
    xlim: tuple[float, float] | None = None,
) -> Path:
    """Writes a PNG of mean learning curves with 95 % percentile-bootstrap bands.

    Args:
      curves: Label -> returns of shape (experiments, episodes).
      path: The PNG file to write.
      title: The figure's title.
      x_scale: Episode index -> x value (e.g. 0.05 for minutes of 3 s episodes).
      x_label: Label of the x axis.
      yardsticks: Label -> return, drawn as horizontal lines.
      styles: Label -> matplotlib line keywords (colour, line style).
      xlim: The x range shown; the y range then fits the curves inside it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    shown_low, shown_high = np.inf, -np.inf
    for label, returns in curves.items():
        returns = np.atleast_2d(returns)
        mean, low, high = bootstrap_band(returns)
        x = (np.arange(returns.shape[1]) + 1) * x_scale
        style = {"lw": 1.2, **(styles or {}).get(label, {})}
        (line,) = ax.plot(x, mean, label=f"{label} (n={returns.shape[0]})", **style)
        ax.fill_between(x, low, high, color=line.get_color(), alpha=0.2, lw=0)
        inside = (x >= xlim[0]) & (x <= xlim[1]) if xlim else slice(None)
        shown_low = min(shown_low, low[inside].min())
        shown_high = max(shown_high, high[inside].max())
    if xlim:
        ax.set_xlim(*xlim)
        pad = 0.05 * (shown_high - shown_low)
        ax.set_ylim(shown_low - pad, shown_high + pad)
    for label, value in (yardsticks or {}).items():
        if not xlim or shown_low - 200 <= value <= shown_high + 200:
            ax.axhline(value, color="0.5", lw=0.8, ls=":")
            ax.annotate(label, (ax.get_xlim()[0], value), ha="left", va="bottom", fontsize=7)
    ax.set_xlabel(x_label)
    ax.set_ylabel("return per episode")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
    return path
