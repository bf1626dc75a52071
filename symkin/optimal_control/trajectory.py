"""The planned trajectory: samples, solver outcome, CSV, JSON and a plot."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trajectory:
    """A planned motion sampled at ``t_k = k T / N``, ``k = 0..N`` (arrays of shape ``(N + 1, n)``).

    ``tau[k]`` is held on ``[t_k, t_k+1)`` (zero-order hold, the way a controller at ``N / T`` Hz applies
    it); ``tau[N]`` is the torque that keeps the final state (``qdd = 0``). ``qdd[k]`` is the forward
    dynamics at ``(q[k], qd[k], tau[k])``, so ``tau = M qdd + C qd + g + friction`` holds at every sample.
    """
    robot: str
    joint_names: list
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    success: bool
    status: str                  # IPOPT's return status, e.g. Solve_Succeeded
    iterations: int
    time_s: float                # wall time of the solve (the one-time builds excluded)
    cost: float
    objective: str               # "torque" (integral of tau^T tau) or "time"
    backend: str = "c"
    limits: dict = field(default_factory=dict)   # "q", "qd", "tau": (lower, upper) arrays (inf: none)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def intervals(self) -> int:
        return len(self.t) - 1

    def csv_text(self) -> str:
        """``t, q_1..q_n, qd_1..qd_n, tau_1..tau_n`` (1-based), one row per sample, full precision."""
        n = self.q.shape[1]
        head = ["t"] + [f"{k}_{i + 1}" for k in ("q", "qd", "tau") for i in range(n)]
        rows = [",".join(head)]
        data = np.column_stack([self.t, self.q, self.qd, self.tau])
        rows += [",".join(repr(float(x)) for x in row) for row in data]
        return "\n".join(rows) + "\n"

    def as_dict(self) -> dict:
        """The JSON of ``symkin plan --json``."""
        return {"robot": self.robot, "success": bool(self.success), "status": self.status,
                "objective": self.objective, "duration": self.duration, "intervals": self.intervals,
                "cost": float(self.cost), "iterations": int(self.iterations), "time_s": float(self.time_s),
                "backend": self.backend, "joint_names": list(self.joint_names),
                "t": self.t.tolist(), "q": self.q.tolist(), "qd": self.qd.tolist(), "tau": self.tau.tolist()}

    def plot(self, path, title=None):
        """Positions, velocities and torques against time, with the limits dashed (PNG)."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        panels = [("q", "position [rad]", self.q), ("qd", "velocity [rad/s]", self.qd), ("tau", "torque [N m]", self.tau)]
        for ax, (key, label, data) in zip(axes, panels):
            bounds = self.limits.get(key)
            for i in range(data.shape[1]):
                if key == "tau":
                    line, = ax.step(self.t, data[:, i], where="post", label=self.joint_names[i], lw=1.2)
                else:
                    line, = ax.plot(self.t, data[:, i], label=self.joint_names[i], lw=1.2)
                for y in ([] if bounds is None else [bounds[0][i], bounds[1][i]]):
                    if np.isfinite(y):
                        ax.axhline(y, color=line.get_color(), ls="--", lw=0.6, alpha=0.6)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, ncol=4, loc="best")
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(title or f"{self.robot}: {self.objective}-optimal plan, {self.duration:.3f} s, "
                              f"{self.intervals} intervals")
        fig.tight_layout()
        fig.savefig(path, dpi=110, format="png")
        plt.close(fig)
