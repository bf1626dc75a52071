"""The fit plot of ``symkin identify --plot``: per joint, measured and predicted torque over time and,
under it, the residual (measured - predicted), in the joint's unit (N m for a revolute joint, N for a
prismatic one). One colour per quantity on every panel: measured grey, predicted blue, residual red."""
from __future__ import annotations

#: the colour of each quantity, the same on every panel
COLOURS = {"measured": "0.55", "predicted": "C0", "residual": "C3"}


def fit_figure(fit, joint_names, robot_name="", units=None):
    """A matplotlib ``Figure`` (Agg): for joint ``k`` a torque panel (``gid`` ``torque_k``) and a
    residual panel below it (``gid`` ``residual_k``), with the RMS residual; ``units`` per joint
    (default ``N m``)."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import numpy as np
    from matplotlib.figure import Figure
    n = fit.measured.shape[1]
    units = list(units) if units is not None else ["N m"] * n
    fig = Figure(figsize=(9, 2.4 * n + 0.8), dpi=100)
    axes = fig.subplots(2 * n, 1, sharex=True, squeeze=False, gridspec_kw={"height_ratios": [3, 1.3] * n})[:, 0]
    rms = fit.residual_rms
    for k in range(n):
        ax, res = axes[2 * k], axes[2 * k + 1]
        ax.set_gid(f"torque_{k}")
        res.set_gid(f"residual_{k}")
        ax.plot(fit.t, fit.measured[:, k], lw=0.8, color=COLOURS["measured"], label="measured")
        ax.plot(fit.t, fit.predicted[:, k], lw=1.0, color=COLOURS["predicted"], label="predicted")
        ax.set_ylabel(f"τ {joint_names[k]}\n({units[k]})", fontsize=8)
        r = np.asarray(fit.measured[:, k]) - np.asarray(fit.predicted[:, k])
        res.plot(fit.t, r, lw=0.7, color=COLOURS["residual"], label="residual")
        res.axhline(0.0, lw=0.5, color="0.3")
        res.set_ylabel(f"residual\n({units[k]})", fontsize=8)
        res.text(0.99, 0.92, f"RMS {rms[k]:.3g} {units[k]}", transform=res.transAxes, ha="right", va="top",
                 fontsize=8)
    handles = [axes[0].lines[0], axes[0].lines[1], axes[1].lines[0]]
    axes[0].legend(handles, [h.get_label() for h in handles], loc="upper left", fontsize=8, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{robot_name}: {fit.method} fit, cond(Y_b) = {fit.cond:.3g}", fontsize=10)
    fig.tight_layout()
    return fig


def joint_units(robot) -> list[str]:
    """``N m`` for a revolute coordinate, ``N`` for a prismatic one."""
    return ["N" if j.type.value == "prismatic" else "N m" for j in robot.coordinates]
