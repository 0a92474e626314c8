"""Fig. 12: stress snapshot, high-stress grains (virial > 1.6 x mean) drawn black."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import EllipseCollection

from ._axes import get_axes


def plot_stress_snapshot(snapshot, disk_diameter: float, ax=None, walls=None):
    """Draw every disk (diameter ``disk_diameter``) black if its grain is high-stress, light grey otherwise.

    walls: optional (x, y) arrays of wall atoms drawn as small dots.
    """
    ax = get_axes(ax, aspect="equal")
    if snapshot.atom_x is not None:
        x, y, high = snapshot.atom_x, snapshot.atom_y, snapshot.high[snapshot.atom_grain]
    else:
        x, y, high = snapshot.x, snapshot.y, snapshot.high
    colors = np.where(high, "black", "0.85")
    d = np.full(len(x), disk_diameter)
    ax.add_collection(EllipseCollection(d, d, 0.0, units="xy", offsets=np.column_stack([x, y]),
                                        offset_transform=ax.transData, facecolors=colors, edgecolors="0.5",
                                        linewidths=0.2))
    if walls is not None:
        ax.plot(walls[0], walls[1], ".", color="C0", ms=1)
    pad = disk_diameter
    ax.set_xlim(np.min(x) - pad, np.max(x) + pad)
    ax.set_ylim(np.min(y) - pad, np.max(y) + pad)
    ax.set_title(f"step {snapshot.step}: {snapshot.high.sum()} grains > threshold", fontsize="small")
    return ax
