"""Drawings of an arm at a configuration (matplotlib, Agg backend, imported lazily).

The arm is drawn as straight links between the origins of its frames (base, every link frame, the
tool; a tree from each link's frame to its children's and to its tool frames), with a small frame
triad (x red, y green, z blue) at each, a larger one at each tool frame, and optionally the manipulability ellipsoid ``{J_v q̇ : |q̇| <= 1}`` of the base Jacobian's
linear rows at the tool (semi-axes: the singular values of ``J_v`` in m/s per rad/s, scaled so
the largest is 0.4 x the arm's reach; the title gives the scale). Planar arms (every frame in the base xy-plane) are drawn in 2-D, others in 3-D.
``labels`` names the frames ``{0}, {1}, ...``, the tool and each joint (at the frame its axis
passes through); ``view`` turns a 3-D drawing; :func:`animate` writes a GIF of a trajectory.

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
    if q.size != robot.nq:
        raise ValueError(f"q has {q.size} values; {robot.name} has {robot.nq} configuration entries")
    free = robot.free_parameters
    if free:
        raise ValueError(f"parameter {free[0]} has no value; give it one (--param {free[0]}=VALUE)")
    F = np.array(robot.function("frames")(q), dtype=float)
    nb = len(robot.joints)
    base = np.array(robot.base.evalf(subs=robot.parameter_values), dtype=float)
    poses = [base] + [F[:, 4 * k:4 * k + 4] for k in range(nb)]
    # a free-flyer is no link: nothing is drawn from the world to the floating base
    segments = [(j.parent + 1, i + 1) for i, j in enumerate(robot.joints) if j.type.value != "free"]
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


def label_places(robot, nposes):
    """``[(pose index, text)]``: the frames ``{0}``, ``{1}``, ... and the tool, and each joint's name at
    the frame its axis passes through (frame i − 1 in standard DH, frame i otherwise)."""
    from ..model import Convention
    from ..printing.notation import one_line
    nb = len(robot.joints)
    out = [(k, "{%d}" % k) for k in range(nb + 1)] + [(k, one_line(t)) for k, t in zip(range(nb + 1, nposes), robot.tips)]
    dh = robot.convention is Convention.DH
    for i, j in enumerate(robot.joints):
        out.append((i if dh else i + 1, one_line(j.name)))
    return out


def merged_labels(robot, origins, tol=1e-6):
    """``[(point, frames text, joints text)]``: the labels of :func:`label_places`, those at one point
    joined (the Puma's wrist: ``{4} {5} {6}``, ``q4, q5, q6``)."""
    groups: list = []
    for k, name in label_places(robot, len(origins)):
        p = origins[k]
        for g in groups:
            if np.linalg.norm(g[0] - p) <= tol:
                break
        else:
            g = (p, [], [])
            groups.append(g)
        (g[1] if name.startswith("{") else g[2]).append(name)
    return [(p, " ".join(f), ", ".join(j)) for p, f, j in groups]


def bounds_of(robot, qs):
    """``(centre, half)`` of a cube (3-D) or square (planar) holding the arm at every ``q`` of ``qs``."""
    pts = np.vstack([np.array([T[0:3, 3] for T in tree_geometry(robot, q)[0]]) for q in qs])
    centre = (pts.max(axis=0) + pts.min(axis=0)) / 2
    reach = max(float(np.max(np.linalg.norm(pts - pts[0], axis=1))), 1e-3)
    half = max(float(np.max(pts.max(axis=0) - pts.min(axis=0))) / 2, 0.12 * reach) * 1.15
    return centre, half


def draw(robot, q, ellipsoid: bool = False, size=(800, 600), title: str | None = None, labels: bool = False,
         view=None, bounds=None):
    """A matplotlib ``Figure`` of ``robot`` at ``q`` (``size`` in pixels at 100 dpi). ``labels``: the
    frames ``{i}``, the tool and the joints' names; ``view``: ``(azimuth, elevation)`` in degrees of a
    3-D drawing; ``bounds``: ``(centre, half)`` of the drawn region (the frames of an animation)."""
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
        if labels:
            for p, frames_text, joints_text in merged_labels(robot, origins):
                for text_, dy, colour in ((frames_text, -12, "0.35"), (joints_text, 8, "0.05")):
                    if text_:
                        ax.annotate(text_, (p[0], p[1]), textcoords="offset points", xytext=(6, dy), fontsize=8,
                                    color=colour, zorder=5, annotation_clip=False)
        if view is not None:
            raise ValueError("--view: a planar arm is drawn in 2-D (in its xy-plane); --view turns 3-D drawings")
        if bounds is not None:
            c, half = bounds
            ax.set_xlim(c[0] - half, c[0] + half)
            ax.set_ylim(c[1] - half, c[1] + half)
            ax.set_aspect("equal", adjustable="box")
        else:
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
        if labels:
            for p, frames_text, joints_text in merged_labels(robot, origins):
                for text_, off, colour in ((frames_text, 0.05, "0.35"), (joints_text, -0.07, "0.05")):
                    if text_:
                        ax.text(p[0], p[1], p[2] + off * reach, text_, fontsize=8, color=colour)
        if view is not None:
            ax.view_init(elev=view[1], azim=view[0])
        allp = np.vstack(pts_all)
        centre = (allp.max(axis=0) + allp.min(axis=0)) / 2
        half = max(float(np.max(allp.max(axis=0) - allp.min(axis=0))) / 2, triad) * 1.1
        if bounds is not None:
            centre, half = bounds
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


def animate(robot, times, qs, path: str, size=(640, 480), title: str | None = None, labels: bool = False,
            view=None, max_frames: int = 200):
    """A GIF of the arm along a trajectory (``qs[k]`` at ``times[k]``), written to ``path`` as it is:
    one frame per sample (evenly subsampled to at most ``max_frames``), each shown for its time step
    (at least 20 ms, GIF's resolution is 10 ms), the same axes in every frame. Returns the frame count."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image
    times = np.asarray(times, dtype=float)
    qs = np.asarray(qs, dtype=float)
    pick = np.unique(np.linspace(0, len(qs) - 1, min(len(qs), max_frames)).round().astype(int))
    bounds = bounds_of(robot, qs[pick])
    frames = []
    for k in pick:
        label = (title + "  " if title else "") + f"t = {times[k]:.3g} s"
        fig = draw(robot, qs[k], size=size, title=label, labels=labels, view=view, bounds=bounds)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[:, :, :3].copy()).convert("P", palette=Image.ADAPTIVE))
    steps = np.diff(times[pick]) if len(pick) > 1 else np.array([0.1])
    durations = [max(20, int(round(1000 * float(dt)))) for dt in np.append(steps, steps[-1])]
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0)
    return len(frames)


def save(fig, path: str):
    """Save a figure as PNG at exactly its pixel size, atomically (temporary file, then rename)."""
    from ..output import atomic_path
    with atomic_path(path) as tmp:
        write_png(fig, tmp)


def write_png(fig, path: str):
    """The figure as PNG at exactly its pixel size, written to ``path`` as it is."""
    fig.savefig(path, format="png", dpi=fig.dpi)
