"""Fig. 2-style pictures: the contact feature over the hand after N successful trials."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from toolcog.functionality.learn import Acquisition
from toolcog.functionality.limb import surface_samples


def save_acquisition_figure(acq: Acquisition, path: str | Path) -> Path:
    """One panel per snapshot: limb outline (grey), F_c voxels (blue), F_t (red arrow).

    Everything is drawn in the limb frame [cm].
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outline, _ = surface_samples(acq.limb, 0.006)
    keys = sorted(acq.snapshots)
    fig = plt.figure(figsize=(4.0 * max(1, len(keys)), 4.4))
    for i, n in enumerate(keys):
        ax = fig.add_subplot(1, max(1, len(keys)), i + 1, projection="3d")
        o = outline * 100.0
        ax.scatter(o[:, 0], o[:, 1], o[:, 2], s=0.3, c="0.75", alpha=0.4, depthshade=False)
        f = acq.voxels.centers[acq.snapshots[n]] * 100.0
        ax.scatter(f[:, 0], f[:, 1], f[:, 2], s=6, c="tab:blue", marker="s", depthshade=False)
        if len(f):
            c = f.mean(axis=0)
            d = acq.direction_limb * 6.0
            ax.quiver(c[0], c[1], c[2], d[0], d[1], d[2], color="red", linewidth=2)
        ax.set_title(
            f"after {n} successful trial{'s' if n > 1 else ''}\n"
            f"{int(acq.snapshots[n].sum())} voxels, r = {acq.snapshot_radius[n] * 100:.1f} cm",
            fontsize=9,
        )
        ax.set_xlabel("x [cm]", fontsize=7)
        ax.set_ylabel("y [cm]", fontsize=7)
        ax.set_zlabel("z [cm]", fontsize=7)
        ax.tick_params(labelsize=6)
        lo, hi = o.min(axis=0), o.max(axis=0)
        mid, half = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        # Look at the touching side: from the task direction, a little from above.
        d = acq.direction_limb
        ax.view_init(
            elev=float(np.degrees(np.arcsin(np.clip(d[2], -1, 1)))) * 0.5 + 20.0,
            azim=float(np.degrees(np.arctan2(d[1], d[0]))) + 30.0,
        )
    fig.suptitle(
        f"{acq.template.task}: contact feature (blue) and task direction (red), hand frame",
        fontsize=10,
    )
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.stem}.partial{out.suffix}")  # atomic: no half-drawn picture
    fig.savefig(partial, dpi=110)
    plt.close(fig)
    partial.replace(out)
    return out
