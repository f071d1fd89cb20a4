# SPDX-License-Identifier: MIT
"""The plotting conventions the examples' plot.py scripts share (kf-hydrofoil, kf-gnss-ins):
legends beside the axes, plain labels on log axes, and how a figure is written."""

import math

from matplotlib.font_manager import FontProperties
from matplotlib.ticker import FuncFormatter, LogLocator, Locator, NullFormatter
import matplotlib.pyplot as plt

# The multiples of a decade that plain_log_ticks may add when 1, 2, 5 label too few ticks, most
# wanted first: SpacedTicks keeps each only if it leaves room for its label.
DENSE_SUBS = (1.0, 5.0, 2.0, 3.0, 1.5, 4.0, 7.0, 6.0, 8.0, 9.0)


def legend_right(ax, **kw):
    """The legend outside the axes, on the right, so that it never hides a curve."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, **kw)


class SpacedTicks(Locator):
    """Ticks from candidates(vmin, vmax) (most wanted first), each kept only if its label stays
    `spacing` label heights away from those kept before; decided when the axes is drawn, so it
    holds for the final size of the axes and the dpi the figure is written at."""

    def __init__(self, candidates, spacing=1.5):
        self.candidates = candidates
        self.spacing = spacing

    def __call__(self):
        vmin, vmax = sorted(self.axis.get_view_interval())
        return self.tick_values(vmin, vmax)

    def tick_values(self, vmin, vmax):
        values = [v for v in self.candidates(vmin, vmax) if vmin <= v <= vmax]
        if self.axis is None or not values:
            return sorted(values)
        axes = self.axis.axes
        scale = self.axis.get_transform()
        lo, hi = scale.transform([vmin, vmax])
        length = axes.bbox.height if self.axis.axis_name == "y" else axes.bbox.width
        size = FontProperties(size=plt.rcParams["%stick.labelsize" % self.axis.axis_name])
        gap = self.spacing * size.get_size_in_points() * axes.figure.dpi / 72.0
        kept, at = [], []
        for v, s in zip(values, scale.transform(values)):
            px = (s - lo) / (hi - lo) * length if hi != lo else 0.0
            if all(abs(px - q) >= gap for q in at):
                kept.append(v)
                at.append(px)
        return sorted(kept)


def decade_multiples(subs):
    """A candidates function for SpacedTicks: subs times the powers of ten over [vmin, vmax]."""
    def candidates(vmin, vmax):
        if vmin <= 0:
            vmin = vmax * 1e-12
        first, last = math.floor(math.log10(vmin)), math.ceil(math.log10(vmax))
        return [s * 10.0 ** e for s in subs for e in range(first, last + 1)]
    return candidates


class _PlainLogLocator(Locator):
    """1, 2, 5 times the powers of ten; when the view holds fewer than four of them (a range of
    less than about a decade, where they leave e.g. only 0.05 and 0.1 to read a value off), the
    other multiples of DENSE_SUBS too, as many as their labels leave room for."""

    def __init__(self):
        self.wide = LogLocator(base=10, subs=(1.0, 2.0, 5.0), numticks=30)
        self.narrow = SpacedTicks(decade_multiples(DENSE_SUBS))

    def set_axis(self, axis):
        super().set_axis(axis)
        self.wide.set_axis(axis)
        self.narrow.set_axis(axis)

    def __call__(self):
        vmin, vmax = sorted(self.axis.get_view_interval())
        return self.tick_values(vmin, vmax)

    def tick_values(self, vmin, vmax):
        wide = self.wide.tick_values(vmin, vmax)
        if sum(1 for v in wide if vmin <= v <= vmax) >= 4:
            return wide
        return self.narrow.tick_values(vmin, vmax)


def plain_log_ticks(ax):
    """Log y axis labelled 0.01, 0.02, 0.05, 0.1 … instead of powers of ten; a range too narrow
    for four of those is labelled at 0.05, 0.06, 0.07 … as well (as many as fit)."""
    ax.yaxis.set_major_locator(_PlainLogLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
    ax.yaxis.set_minor_formatter(NullFormatter())


def finish(fig, path, dpi):
    """Lays out, writes and closes `fig`, and says where it went."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi, pil_kwargs={"optimize": True})
    plt.close(fig)
    print("wrote", path)
