"""Plots of retargeted trajectories (matplotlib, imported when called; Agg backend, no display)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.core.validation import filled
from rwsdk.errors import MissingDependencyError
from rwsdk.io.atomic import atomic_write


def plot_trajectories(trajectories: Mapping[str, RobotTrajectory], path: str | Path) -> Path:
    """One row per embodiment: TCP x/y/z over time (reached solid, target dashed) and gripper closure.

    Frames that did not converge are shaded. Written atomically as PNG.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependencyError("matplotlib", "plot") from None
    n = len(trajectories)
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.2 * n + 0.6), squeeze=False, gridspec_kw={"width_ratios": [3, 1]})
    for row, (name, tr) in zip(axes, trajectories.items()):
        t = tr.timestamps - tr.timestamps[0]
        ax, axg = row
        for k, (axis, colour) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
            if tr.ee_poses is not None:
                ax.plot(t, tr.ee_poses[:, k, 3], color=colour, lw=1.4, label=f"{axis} reached")
            if tr.targets is not None:
                ax.plot(t, tr.targets[:, k, 3], color=colour, lw=0.9, ls="--", label=f"{axis} target")
        bad = ~filled(tr.converged, "RobotTrajectory.converged")
        if bad.any():
            ax.fill_between(t, 0, 1, where=bad, transform=ax.get_xaxis_transform(), color="0.85", label="not converged")
        ax.set_ylabel(f"{name}\nTCP [m]")
        if tr.gripper is not None:
            axg.step(t, tr.gripper, where="post", color="k")
        axg.set_ylim(-0.05, 1.05)
        axg.set_ylabel("closure")
    axes[0, 0].legend(ncol=4, fontsize=7, loc="upper left")
    axes[0, 0].set_title("TCP position in the canonical frame")
    axes[0, 1].set_title("gripper")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.tight_layout()
    path = Path(path)
    with atomic_write(path) as fh:
        fig.savefig(fh, format="png", dpi=90)
    plt.close(fig)
    return path
