"""Learning curves: the mean return over experiments with a 95 % bootstrap band."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mlac.app.stats import bootstrap_band, bootstrap_interval

#: The line styles of yardsticks given without one, in turn: each its own.
YARDSTICK_STYLES = (
    {"color": "0.4", "ls": ":", "lw": 1.1},
    {"color": "0.4", "ls": "-.", "lw": 0.9},
    {"color": "k", "ls": (0, (8, 3)), "lw": 0.9},
    {"color": "0.55", "ls": (0, (1, 3)), "lw": 1.1},
)
#: The 95 % band: its fill's opacity, and the opacity of the thin lines at its edges.
BAND_ALPHA, BAND_EDGE_ALPHA = 0.3, 0.6


def _yardstick(i: int, given: float | tuple[float, Mapping[str, Any]]):
    """(value, line keywords) of a yardstick given as a value or as (value, style)."""
    if isinstance(given, tuple):
        value, style = given
        return float(value), {"lw": 0.8, **dict(style)}
    return float(given), dict(YARDSTICK_STYLES[i % len(YARDSTICK_STYLES)])


def learning_curve(
    curves: dict[str, np.ndarray],
    path: str | Path,
    title: str = "",
    x_scale: float = 1.0,
    x_label: str = "episode",
    yardsticks: Mapping[str, float | tuple[float, Mapping[str, Any]]] | None = None,
    styles: dict[str, dict] | None = None,
    xlim: tuple[float, float] | None = None,
    finals: dict[str, np.ndarray] | None = None,
) -> Path:
    """Writes a PNG of mean learning curves with 95 % percentile-bootstrap bands.

    Rows holding NaN (experiments that diverged) are left out; the legend gives n, and
    "n of N" where some were left out.

    Args:
      curves: Label -> returns of shape (experiments, episodes).
      path: The PNG file to write.
      title: The figure's title.
      x_scale: Episode index -> x value (e.g. 0.05 for minutes of 3 s episodes).
      x_label: Label of the x axis.
      yardsticks: Label -> return, or (return, matplotlib line keywords), drawn as a
        horizontal line and named in the legend (a yardstick outside a zoomed range is named
        there with "off the scale"); one given without a style gets the next of
        ``YARDSTICK_STYLES``, so that each has a style of its own.
      styles: Label -> matplotlib line keywords (colour, line style).
      xlim: The x range shown; the y range then fits the curves inside it.
      finals: Label -> per-experiment returns of a greedy final episode, drawn on its own
        in a narrow panel at the right: a marker at the mean with its 95 % bootstrap
        interval, in the curve's colour.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finals = {k: v for k, v in (finals or {}).items() if np.isfinite(v).any()}
    if finals:
        fig, (ax, side) = plt.subplots(
            1,
            2,
            figsize=(7.8, 4.2),
            dpi=120,
            sharey=True,
            gridspec_kw={"width_ratios": [7, 1], "wspace": 0.05},
        )
    else:
        fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    shown_low, shown_high = np.inf, -np.inf
    colours, banded = {}, []
    for label, returns in curves.items():
        returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
        total = returns.shape[0]
        returns = returns[~np.isnan(returns).any(axis=1)]
        x = (np.arange(returns.shape[1]) + 1) * x_scale
        inside = (x >= xlim[0]) & (x <= xlim[1]) if xlim else np.ones(x.size, bool)
        n = f"n={returns.shape[0]}" + (f" of {total}" if returns.shape[0] < total else "")
        style = {"lw": 1.2, **(styles or {}).get(label, {})}
        if returns.shape[0] and inside.any():
            x = x[inside]
            mean, low, high = bootstrap_band(returns[:, inside])
            (line,) = ax.plot(x, mean, label=f"{label} ({n})", **style)
            colour = line.get_color()
            ax.fill_between(x, low, high, color=colour, alpha=BAND_ALPHA, lw=0)
            for edge in (low, high):  # the band's edges, visible where the band is thin
                ax.plot(x, edge, color=colour, alpha=BAND_EDGE_ALPHA, lw=0.5, ls="-")
            if returns.shape[0] > 1:
                banded.append(colour)
            shown_low = min(shown_low, low.min())
            shown_high = max(shown_high, high.max())
            colours[label] = line.get_color()
        else:
            colours[label] = style.get("color")
    if banded:  # one legend entry for the bands: in the band's colour where there is one
        one = len(set(banded)) == 1
        band_label = "95 % band" if one else "95 % bands (in each curve's colour)"
        colour = banded[0] if one else "0.5"
        ax.fill_between([], [], [], color=colour, alpha=BAND_ALPHA, lw=0, label=band_label)
    if finals:
        for i, (label, final) in enumerate(finals.items()):
            value, ci = bootstrap_interval(final)
            low, high = (ci.low, ci.high) if np.isfinite(ci.low) else (value, value)
            side.errorbar(
                [i],
                [value],
                yerr=[[value - low], [high - value]],
                fmt="o",
                ms=4,
                color=colours.get(label),
                capsize=2,
                lw=1,
            )
            shown_low, shown_high = min(shown_low, low), max(shown_high, high)
        side.set_xlim(-0.7, len(finals) - 0.3)
        side.set_xticks(range(len(finals)), list(finals), rotation=90, fontsize=6)
        side.set_title("greedy final\n(mean, 95 % CI)", fontsize=7)
        side.grid(alpha=0.3, axis="y")
    if not np.isfinite(shown_low):
        shown_low, shown_high = -1.0, 0.0
    sticks = {label: _yardstick(i, v) for i, (label, v) in enumerate((yardsticks or {}).items())}
    visible = {
        label: not xlim or shown_low - 200 <= value <= shown_high + 200
        for label, (value, _) in sticks.items()
    }
    if xlim:
        ax.set_xlim(*xlim)
        near = [v for k, (v, _) in sticks.items() if visible[k]]
        shown_low, shown_high = min([shown_low, *near]), max([shown_high, *near])
        pad = 0.05 * max(shown_high - shown_low, 1.0)
        ax.set_ylim(shown_low - pad, shown_high + pad)
    for label, (value, style) in sticks.items():
        if visible[label]:
            ax.axhline(value, label=label, **style)
            if finals:
                side.axhline(value, **style)
        else:
            ax.plot([], [], label=f"{label}, off the scale", **style)
    ax.set_xlabel(x_label)
    ax.set_ylabel("return per episode")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    if not finals:
        fig.tight_layout()
    else:
        fig.subplots_adjust(left=0.1, right=0.97, bottom=0.2, top=0.9)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
    return path
