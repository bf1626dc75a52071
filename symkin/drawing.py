"""Drawings of an arm at a configuration (matplotlib, Agg backend, imported lazily).

The arm is drawn as straight links between the origins of its frames (base, every link frame, the
tool; a tree from each link's frame to its children's and to its tool frames), with a small frame
triad (x red, y green, z blue) at each, a larger one at each tool frame, and optionally the manipulability ellipsoid ``{J_v q̇ : |q̇| <= 1}`` of the base Jacobian's
linear rows at the tool (semi-axes: the singular values of ``J_v`` in m/s per rad/s, scaled so
the largest is 0.4 x the arm's reach; the title gives the scale). Planar arms (every frame in the base xy-plane) are drawn in 2-D, others in 3-D.

Numbers come from ``robot.function("frames")`` (every link frame and the first tool frame),
``robot.function("fk", link=...)`` for the other tips of a tree, and ``robot.function("jacobian")``.
"""
from __future__ import annotations

import numpy as np

AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")


def arm_geometry(robot, q):
    """``(poses, J_v)``: the 4x4 poses (base, link frames..., tool) and the 3 x n linear Jacobian
    (of the single tip; ``None`` for a tree)."""
    poses, _, _ = tree_geometry(robot, q)
    J = None
    if len(robot.tips) == 1:
        J = np.array(robot.function("jacobian")(q), dtype=float)[0:3, :]
    return poses, J


def tree_geometry(robot, q):
    """``(poses, segments, tips)``: the 4x4 poses (base, every moving link's frame, then every tip),
    the links drawn as index pairs into ``poses`` (parent frame -> child frame), and the indices of
    the tips. A serial chain's segments join consecutive frames."""
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != robot.n:
        raise ValueError(f"q has {q.size} values; {robot.name} has {robot.n} joints")
    free = robot.free_parameters
    if free:
        raise ValueError(f"parameter {free[0]} has no value; give it one (--param {free[0]}=VALUE)")
    F = np.array(robot.function("frames")(q), dtype=float)
    nb = len(robot.joints)
    base = np.array(robot.base.evalf(subs=robot.parameter_values), dtype=float)
    poses = [base] + [F[:, 4 * k:4 * k + 4] for k in range(nb)]
    segments = [(j.parent + 1, i + 1) for i, j in enumerate(robot.joints)]
    tips = []
    for k, tip in enumerate(robot.tips):
        T = F[:, 4 * nb:4 * nb + 4] if k == 0 else np.array(robot.function("fk", link=tip)(q), dtype=float)
        poses.append(T)
        tips.append(len(poses) - 1)
        segments.append((robot.link(tip).joint + 1, len(poses) - 1))
    return poses, segments, tips


def is_planar(poses, tol=1e-9) -> bool:
    """Every frame origin in the plane z = 0 and every z axis along the base z."""
    return all(abs(T[2, 3]) < tol and abs(abs(T[2, 2]) - 1) < tol for T in poses)


def draw(robot, q, ellipsoid: bool = False, size=(800, 600), title: str | None = None):
    """A matplotlib ``Figure`` of ``robot`` at ``q`` (``size`` in pixels at 100 dpi)."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    poses, segments, tips = tree_geometry(robot, q)
    if ellipsoid and len(tips) != 1:
        raise ValueError(f"the manipulability ellipsoid is drawn at a single tool frame; {robot.name} has "
                         f"{len(tips)} tips")
    Jv = np.array(robot.function("jacobian")(q), dtype=float)[0:3, :] if ellipsoid else None
    w, h = size
    fig = Figure(figsize=(w / 100.0, h / 100.0), dpi=100)
    origins = np.array([T[0:3, 3] for T in poses])
    with np.errstate(all="ignore"):
        reach = max(float(np.max(np.linalg.norm(origins - origins[0], axis=1))), 1e-3)
    if not (np.isfinite(reach) and reach < 1e150 and all(np.all(np.isfinite(T)) for T in poses)
            and (Jv is None or np.all(np.isfinite(Jv)))):
        raise ValueError(f"{robot.name} at this q reaches beyond the range a drawing can hold (its frames or "
                         f"Jacobian overflow a double); nothing drawn: give the lengths in moderate units")
    triad = 0.12 * reach
    planar = is_planar(poses)
    U = s = None
    if ellipsoid:
        rows = Jv[0:2, :] if planar else Jv
        U, s, _ = np.linalg.svd(rows)
    w_manip = None
    scale = 1.0
    if ellipsoid:
        prod = np.linalg.det(rows @ rows.T)
        w_manip = float(np.sqrt(max(prod, 0.0)))
        # drawn at a scale that keeps it beside the arm: the largest semi-axis 0.4 x reach
        if s[0] > 0:
            scale = 0.4 * reach / float(s[0])
        s = s * scale
    if planar:
        ax = fig.add_subplot(1, 1, 1)
        for a, b in segments:
            ax.plot(origins[[a, b], 0], origins[[a, b], 1], "-", color="0.25", lw=4, solid_capstyle="round", zorder=2)
        ax.plot(origins[1:tips[0], 0], origins[1:tips[0], 1], "o", color="0.1", ms=7, zorder=3)
        ax.plot(origins[0, 0], origins[0, 1], "s", color="0.1", ms=10, zorder=3)
        for k, T in enumerate(poses):
            L = triad * (1.8 if k in tips else 1.0)
            for a in range(2):
                d = T[0:3, a] * L
                ax.annotate("", xy=(T[0, 3] + d[0], T[1, 3] + d[1]), xytext=(T[0, 3], T[1, 3]),
                            arrowprops=dict(arrowstyle="-|>", color=AXIS_COLOURS[a], lw=1.5), zorder=4)
        if ellipsoid:
            t = np.linspace(0, 2 * np.pi, 200)
            pts = U @ np.diag(s) @ np.vstack([np.cos(t), np.sin(t)])
            p = origins[tips[0]]
            ax.plot(p[0] + pts[0], p[1] + pts[1], "-", color="tab:purple", lw=1.5, zorder=1)
            ax.fill(p[0] + pts[0], p[1] + pts[1], color="tab:purple", alpha=0.12, zorder=1)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    else:
        ax = fig.add_subplot(1, 1, 1, projection="3d")
        for a, b in segments:
            ax.plot(origins[[a, b], 0], origins[[a, b], 1], origins[[a, b], 2], "-", color="0.25", lw=4)
        inner = origins[1:tips[0]]
        ax.scatter(inner[:, 0], inner[:, 1], inner[:, 2], color="0.1", s=25, depthshade=False)
        ax.scatter(*origins[0], color="0.1", marker="s", s=60, depthshade=False)
        for k, T in enumerate(poses):
            L = triad * (1.8 if k in tips else 1.0)
            for a in range(3):
                d = T[0:3, a] * L
                ax.plot([T[0, 3], T[0, 3] + d[0]], [T[1, 3], T[1, 3] + d[1]], [T[2, 3], T[2, 3] + d[2]],
                        color=AXIS_COLOURS[a], lw=1.5)
        pts_all = [origins]
        if ellipsoid:
            u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 16))
            sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
            E = np.einsum("ij,jkl->ikl", U @ np.diag(s), sphere)
            p = origins[tips[0]]
            ax.plot_surface(p[0] + E[0], p[1] + E[1], p[2] + E[2], color="tab:purple", alpha=0.18, linewidth=0)
            pts_all.append((p[:, None] + E.reshape(3, -1)).T)
        allp = np.vstack(pts_all)
        centre = (allp.max(axis=0) + allp.min(axis=0)) / 2
        half = max(float(np.max(allp.max(axis=0) - allp.min(axis=0))) / 2, triad) * 1.1
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        try:
            ax.set_box_aspect((1, 1, 1))
        except AttributeError:  # pragma: no cover - old matplotlib
            pass
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    qtxt = ", ".join(f"{x:.3g}" for x in np.asarray(q, dtype=float))
    label = title or f"{robot.name} at q = [{qtxt}]"
    if w_manip is not None:
        label += (f"\nmanipulability ellipsoid of J_v (w = {w_manip:.4g}; "
                  f"1 m/s per rad/s drawn as {scale:.3g} m)")
    ax.set_title(label, fontsize=10, parse_math=False)      # the user's text as written: no TeX
    return fig


def save(fig, path: str):
    """Save a figure as PNG at exactly its pixel size, atomically (temporary file, then rename)."""
    from .output import atomic_path
    with atomic_path(path) as tmp:
        write_png(fig, tmp)


def write_png(fig, path: str):
    """The figure as PNG at exactly its pixel size, written to ``path`` as it is."""
    fig.savefig(path, format="png", dpi=fig.dpi)
