"""Plots of a run: human and robot joint angles over time (PNG, matplotlib Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _series(records: list[dict], key: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    t = np.array([r.get("t", i / 30.0) for i, r in enumerate(records)], dtype=float)
    names: list[str] = []
    for r in records:
        for n in (r.get(key) or {}):
            if n not in names:
                names.append(n)
    out = {}
    for n in names:
        out[n] = np.array([(r.get(key) or {}).get(n, np.nan) if (r.get(key) or {}).get(n) is not None
                           else np.nan for r in records], dtype=float)
    return t, out


def plot_joints(records: list[dict], path: str | Path, key: str = "human",
                truth: list[dict] | None = None, title: str | None = None) -> Path | None:
    """One panel per finger, the joint angles (deg) of ``key`` over time (s).

    With ``truth`` (contract-3 records of the same frames) the true angles are
    drawn dashed beside the measured ones. Frames whose state is ``lost`` are
    shaded. Returns the path, or None when there is nothing to plot.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, series = _series(records, key)
    if not series:
        return None
    groups: dict[str, list[str]] = {}
    for n in series:
        groups.setdefault(n.split("_")[0], []).append(n)
    tt, tser = _series(truth, key) if truth else (None, {})
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 1.9 * len(groups) + 0.6), sharex=True,
                             squeeze=False)
    lost = np.array([r.get("state") == "lost" for r in records])
    for ax, (finger, names) in zip(axes[:, 0], groups.items()):
        for k, n in enumerate(names):
            color = f"C{k}"
            ax.plot(t, series[n], color=color, lw=1.4, label=n.split("_", 1)[1])
            if n in tser:
                ax.plot(tt, tser[n], color=color, lw=1.0, ls="--")
        if lost.any():
            ax.fill_between(t, 0, 1, where=lost, color="red", alpha=0.12,
                            transform=ax.get_xaxis_transform(), step="mid")
        ax.set_ylabel(f"{finger}\n(deg)")
        ax.legend(loc="upper left", fontsize=7, ncol=4, frameon=False)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title or f"{key} joint angles" + (" (dashed: truth)" if truth else ""), fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
