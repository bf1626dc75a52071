"""``symkin simulate ROBOT TRAJ.csv [--noise SIGMA] [--seed S] [--friction VISCOUS,COULOMB] [--out
measured.csv]``: the torques of symkin's own model of ROBOT along a trajectory, with stated seeded
noise -- a ``measured.csv`` (columns ``t, q_i, qd_i, qdd_i, tau_i``, as ``symkin identify`` reads) to
try identification on."""
from __future__ import annotations

import sys

from ..errors import UserError
from .options import (add_robot_args, apply_params, check_finite_option, check_output_file, load_robot, parse_numbers,
                      write_output)


def add_args(p):
    add_robot_args(p)
    p.add_argument("trajectory", metavar="TRAJ.csv",
                   help="columns t, q_1..q_n and optionally qd_i, qdd_i (what symkin excite writes); without "
                        "qd, qdd they are central differences of q")
    p.add_argument("--out", default="measured.csv", metavar="CSV",
                   help="write t, q_i, qd_i, qdd_i, tau_i here (default measured.csv)")
    p.add_argument("--noise", type=float, default=0.0, metavar="SIGMA",
                   help="standard deviation of the Gaussian noise added to every torque, N m or N (default 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument("--friction", default=None, metavar="VISCOUS,COULOMB",
                   help="replace the model's friction on every joint by VISCOUS*qd + COULOMB*sign(qd) "
                        "(default: the model's own)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value (repeatable)")
    p.add_argument("--force", action="store_true", help="replace an existing --out that symkin did not write")


def run(args) -> int:
    import numpy as np

    from ..identification.data import write_csv
    from ..identification.simulate import read_trajectory, simulate
    if not args.out.lower().endswith(".csv"):
        raise UserError(f"--out {args.out!r}: the measurements are a CSV file (name it .csv)")
    check_output_file(args.out, kind="simulate", force=args.force)
    check_finite_option(args.noise, "--noise", low=0)
    friction = parse_numbers(args.friction, "friction")
    if friction is not None:
        if len(friction) != 2:
            raise UserError(f"--friction: give VISCOUS,COULOMB (two numbers), not {len(friction)}")
        for v in friction:
            check_finite_option(v, "--friction", low=0)
    robot = apply_params(load_robot(args), args.param)
    t, q, qd, qdd = read_trajectory(args.trajectory, robot.nq, nv=robot.nv if robot.multi_dof else None)
    if robot.multi_dof:
        from ..batch import check_unit
        check_unit(robot, args.trajectory, 0, q)
    tau = simulate(robot, q, qd, qdd, noise=args.noise, seed=args.seed, friction=friction)
    if not np.all(np.isfinite(tau)):
        raise UserError("the simulated torques are not finite (an overflow of the trajectory); nothing written")
    write_output(args.out, "simulate", lambda tmp: write_csv(tmp, t, {"q": q, "qd": qd, "qdd": qdd, "tau": tau}),
               force=args.force)
    fr = "the model's friction" if friction is None else \
        f"friction {friction[0]:g} qd + {friction[1]:g} sign(qd) on every joint"
    print(f"{robot.name}: {len(t)} samples of tau from symkin's model, {fr}, Gaussian noise sigma = "
          f"{args.noise:g} (seed {args.seed})", file=sys.stderr)
    from .verbosity import wrote
    wrote(args.out)
    return 0
