# SPDX-License-Identifier: MIT
"""The plotting conventions the examples' plot.py scripts share (kf-hydrofoil, kf-gnss-ins):
legends beside the axes, plain labels on log axes, and how a figure is written."""

from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
import matplotlib.pyplot as plt


def legend_right(ax, **kw):
    """The legend outside the axes, on the right, so that it never hides a curve."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, **kw)


def plain_log_ticks(ax):
    """Log y axis labelled 0.01, 0.02, 0.05, 0.1 … instead of powers of ten."""
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0), numticks=30))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
    ax.yaxis.set_minor_formatter(NullFormatter())


def finish(fig, path, dpi):
    """Lays out, writes and closes `fig`, and says where it went."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi, pil_kwargs={"optimize": True})
    plt.close(fig)
    print("wrote", path)
