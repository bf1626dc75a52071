"""``symkin identify ROBOT DATA... [--method ls|wls|physical] [--json] [--out FILE] [--plot PNG]
[--dask ADDRESS|local:N]``: the robot's dynamic parameters from measured joint positions and torques
(one CSV in memory, or a log of many CSV/Parquet/NPZ files streamed)."""
from __future__ import annotations

import os

import numpy as np

from ..errors import UserError
from ..limits import MAX_REGRESSOR_ENTRIES
from .verbosity import step, wrote
from .options import (add_robot_args, apply_params, check_output_file, load_robot, number_option, print_json,
                      write_output)

#: columns of the regressor per joint (10 inertial, rotor inertia, viscous, Coulomb, offset)
PARAMETERS_PER_JOINT = 14


def add_args(p):
    add_robot_args(p)
    p.add_argument("data", metavar="DATA", nargs="+",
                   help="CSV with columns t, q_1..q_n, tau_1..tau_n (and optionally qd_*, qdd_*); or many "
                        "files and globs (.csv, .parquet, .npz), streamed in chunks")
    p.add_argument("--dask", default=None, metavar="ADDRESS|local:N",
                   help="run the chunks as Dask tasks on the scheduler at ADDRESS, or on a local cluster of "
                        "N workers (pip install 'symkin[dask]')")
    p.add_argument("--chunk-rows", type=int, default=None, metavar="N",
                   help="rows per chunk when streaming (default 16384; memory: about 30 N n doubles)")
    p.add_argument("--progress", action="store_true",
                   help="show rows, rows/s and the time left on stderr even when it is not a terminal")
    p.add_argument("--method", default="ls", choices=("ls", "wls", "physical"),
                   help="ls: least squares on the base parameters (default); wls: weighted by each joint's "
                        "residual variance; physical: physically consistent standard parameters (IPOPT)")
    p.add_argument("--cutoff", type=number_option, default=None, metavar="HZ",
                   help="low-pass cut-off for estimating qd, qdd when the CSV has none (default: 10 Hz, "
                        "at most a fifth of the sampling rate)")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="write the identified robot (physical parameters): .yaml/.yml a YAML spec (for a "
                        "URDF chain: a poe spec), .urdf (URDF robots) the URDF with the identified inertials")
    p.add_argument("--plot", default=None, metavar="PNG", help="plot measured and predicted torques per joint")
    p.add_argument("--no-friction", action="store_true", help="leave the friction columns fv, fc, off out")
    p.add_argument("--no-rotor", action="store_true", help="leave the rotor inertia columns Ia out")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value (repeatable)")
    p.add_argument("--force", action="store_true",
                   help="replace the --out/--plot files even if symkin did not write them")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from ..io import identified
    from ..identification.data import read_csv
    from ..identification.estimation import identify
    robot = apply_params(load_robot(args), args.param)
    if args.out:
        check_output_file(args.out, kind="identify", force=args.force)
        ok = identified.suffix_for(robot)
        if not args.out.lower().endswith(ok):
            raise UserError(f"--out {args.out!r}: {robot.name}'s identified model is written as "
                            f"{' or '.join(ok)} (a {'URDF or a ' if '.urdf' in ok else ''}YAML spec); name the file so")
    if args.plot:
        check_output_file(args.plot, "--plot", kind="identify", force=args.force)
        if not args.plot.lower().endswith(".png"):
            raise UserError(f"--plot {args.plot!r}: the plot is a PNG file (name it .png)")
    if args.cutoff is not None and not args.cutoff > 0:
        raise UserError("--cutoff: must be a positive frequency in Hz")
    method = args.method
    if args.chunk_rows is not None and not args.chunk_rows >= 1:
        raise UserError("--chunk-rows: must be a positive number of rows")
    floating = robot.nq != robot.nv
    if floating and (args.out or streamed(args)):
        raise UserError(f"{robot.name} has a floating base: identify fits it from one CSV file and reports the "
                        f"base parameters (text, --json); {'--out (writing the identified model)' if args.out else 'a streamed log'} "
                        f"is for fixed-base robots")
    if streamed(args):
        if args.plot:
            raise UserError("--plot draws one file read in memory; a streamed log (several files, Parquet, "
                            "NPZ, --dask or --chunk-rows) keeps no per-sample torques to plot")
        from ..identification.stream import identify_log
        from ..batch.logs import CHUNK
        fit, samples = identify_log(robot, args.data, method, friction=not args.no_friction,
                                    rotor=not args.no_rotor, standard=bool(args.out), cutoff=args.cutoff,
                                    chunk=args.chunk_rows or CHUNK, dask=args.dask, progress=args.progress)
        source = f"{len(samples.files)} files" if len(samples.files) > 1 else os.path.basename(samples.files[0])
    else:
        data = args.data[0]
        if not os.path.isfile(data):
            raise UserError(f"{data}: no such file")
        samples = read_csv(data, robot.n, args.cutoff, robot=robot)
        columns = PARAMETERS_PER_JOINT * robot.n
        if samples.N * robot.n * columns > MAX_REGRESSOR_ENTRIES:
            raise UserError(f"{data}: {samples.N} samples of {robot.n} joints make a regressor of more than "
                            f"{MAX_REGRESSOR_ENTRIES:.0e} entries; subsample the file, or stream it with "
                            f"--chunk-rows (docs/cli.md, 'Bounds')")
        try:
            with step(f"identify: {method} fit of {samples.N} samples of {robot.n} joints"):
                fit = identify(robot, samples, method, friction=not args.no_friction, rotor=not args.no_rotor,
                               standard=bool(args.out))
        except np.linalg.LinAlgError as exc:
            raise UserError(f"{data}: the least-squares problem cannot be solved with these samples ({exc}); "
                            f"check the units and the magnitudes") from None
        source = os.path.basename(data)
    if not _finite(fit):
        raise UserError(f"{source}: the fit is not finite (an overflow: check the units and the magnitudes of "
                        f"the samples); nothing written")
    if args.out and fit.nonphysical:
        from ..identification.feasible import refusal
        raise UserError(refusal(fit))
    note = f"{method} fit of {source} ({fit.samples} samples)"
    if args.out:
        write_output(args.out, "identify", lambda tmp: identified.write_model(robot, fit.standard, tmp, note,
                                                                           kind=identified.kind_of(args.out)),
                     force=args.force)
    if args.plot:
        from ..report.drawing import write_png
        from ..identification.plotting import fit_figure
        from ..identification.plotting import joint_units
        figure = fit_figure(fit, row_names(robot), robot.name, row_units(robot, joint_units(robot)))
        write_output(args.plot, "identify", lambda tmp: write_png(figure, tmp), force=args.force, option="--plot")
    if args.json:
        out = {"robot": robot.name, **fit.as_dict(), "joints": row_names(robot),
               "estimated_rates": samples.estimated, "cutoff": samples.cutoff}
        if hasattr(samples, "files"):
            out.update(files=samples.files, rows_per_second=samples.rows_per_s)
        if args.out:
            out["out"] = args.out
        if args.plot:
            out["plot"] = args.plot
        print_json(out, "the identified parameters")
    else:
        print(report(robot, fit, samples))
    for what, path in (("identified robot", args.out), ("plot", args.plot)):
        if path:
            wrote(path, what)
    return 0


def row_names(robot) -> list:
    """A name per row of ``tau`` (per velocity coordinate): the joints, and ``root_joint_vx ... _wz``
    for the six base-wrench rows of a floating base."""
    from ..joints import V_LABELS
    return [nm for j in robot.coordinates
            for nm in ([f"{j.name}_{lb}" for lb in V_LABELS[j.type]] if j.multi_dof else [j.name])]


def row_units(robot, units) -> list:
    """``units`` (one per coordinate joint) spread over the rows of ``tau``: ``N`` for the base force
    rows of a free-flyer, ``N m`` for its torque rows (``N m`` for the rows of other multi-DoF joints)."""
    from ..model import JointType
    out = []
    for j, u in zip(robot.coordinates, units):
        if j.type is JointType.FREE:
            out += ["N"] * 3 + ["N m"] * 3
        elif j.multi_dof:
            out += (["N", "N", "N m"] if j.type is JointType.PLANAR else ["N m"] * j.nv)
        else:
            out.append(u)
    return out


def _finite(fit) -> bool:
    """The estimates, their standard deviations where defined, the residuals and cond are finite numbers."""
    values = [fit.theta, fit.residual_rms] + ([fit.standard] if fit.standard is not None else [])
    try:
        return all(np.all(np.isfinite(np.asarray(v, float))) for v in values)
    except (TypeError, ValueError):
        return False


def _g(x, spec, missing="n/a") -> str:
    """``format(x, spec)``, or ``missing`` (padded alike) for a value that is not finite: no inf/nan printed."""
    try:
        ok = np.isfinite(float(x))
    except (TypeError, ValueError):
        ok = False
    if ok:
        return format(float(x), spec)
    width = "".join(ch for ch in spec.split(".")[0] if ch.isdigit())
    return missing.rjust(int(width)) if width else missing


def streamed(args) -> bool:
    """Whether ``identify`` streams (several files or globs, not a CSV, ``--dask``, ``--chunk-rows``)."""
    import glob
    d = args.data
    return (len(d) > 1 or glob.has_magic(d[0]) or not d[0].lower().endswith(".csv") or args.dask is not None
            or args.chunk_rows is not None)


def report(robot, fit, samples) -> str:
    """The text report: the estimates with their standard deviations, the residuals, cond(Y_b)."""
    rates = (f"qd, qdd estimated ({samples.cutoff:g} Hz zero-phase low-pass, central differences)"
             if samples.estimated else "qd, qdd from the file")
    lines = [f"{robot.name}: {fit.method} on {fit.samples} samples, {rates}",
             f"{len(fit.names)} base parameters; cond(Y_b) = {_g(fit.cond, '.4g', 'infinite')} with unit-norm "
             f"columns ({_g(fit.cond_raw, '.4g', 'infinite')} as is)", ""]
    width = max(len(nm) for nm in fit.names + ["parameter"])
    lines.append(f"  {'parameter':<{width}}  {'value':>13}  {'std':>11}  {'rel std':>9}")
    bounds = fit.base_bound or [None] * len(fit.names)
    for nm, v, s, r, bd in zip(fit.names, fit.theta, fit.std, fit.rel_std, bounds):
        rs = f"{r:8.2f}%" if np.isfinite(r) else "n/a"
        mark = {"at": "  at bound 0", "beyond": "  below bound 0 (not physical)"}.get(bd, "")
        lines.append(f"  {nm:<{width}}  {_g(v, '13.6g')}  {_g(s, '11.3g')}  {rs:>9}{mark}")
    lines.append("")
    if fit.moves:
        shown = ", ".join(f"{m.name} {m.before:.4g} -> {m.after:.4g}" for m in fit.moves[:8])
        lines.append(f"projected onto the physically feasible set ({len(fit.moves)} values, largest move "
                     f"{max(m.moved for m in fit.moves):.3g}): {shown}{', ...' if len(fit.moves) > 8 else ''}")
    if fit.standard is not None and fit.at_bound:
        names = [nm for nm in fit.standard_names if nm in fit.at_bound]
        lines.append(f"standard parameters at a bound ({len(names)}): {', '.join(names)}")
    if fit.nonphysical:
        lines.append("not physically consistent: " + "; ".join(fit.nonphysical))
    lines.append("residual RMS per joint: " + ", ".join(f"{nm} {_g(x, '.4g')}" for nm, x in
                                                        zip(row_names(robot), fit.residual_rms)))
    if fit.standard is not None and fit.method == "physical":
        lines.append(f"physically consistent standard parameters: {len(fit.standard)} (in --json and --out); "
                     f"{fit.iterations} Newton steps of the barrier method")
    return "\n".join(lines)
