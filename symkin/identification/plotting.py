"""The fit plot of ``symkin identify --plot``: measured and predicted torque of every joint over time."""
from __future__ import annotations


def fit_figure(fit, joint_names, robot_name=""):
    """A matplotlib ``Figure`` (Agg): one panel per joint, measured and predicted torque, the RMS residual."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    n = fit.measured.shape[1]
    fig = Figure(figsize=(9, 1.8 * n + 0.8), dpi=100)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    rms = fit.residual_rms
    for k, ax in enumerate(axes):
        ax.plot(fit.t, fit.measured[:, k], lw=0.8, color="0.55", label="measured")
        ax.plot(fit.t, fit.predicted[:, k], lw=1.0, color="C0", label="predicted")
        ax.set_ylabel(f"τ {joint_names[k]}")
        ax.text(0.99, 0.95, f"RMS residual {rms[k]:.3g}", transform=ax.transAxes, ha="right", va="top",
                fontsize=8)
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{robot_name}: {fit.method} fit, cond(Y_b) = {fit.cond:.3g}", fontsize=10)
    fig.tight_layout()
    return fig
