"""``symkin excite ROBOT --out traj.csv [--harmonics K --period T --rate HZ] [--seed S]``: an optimised
excitation trajectory for identification (finite Fourier series, minimum condition number)."""
from __future__ import annotations


from ..cli import UserError, add_robot_args, apply_params, check_output_file, load_robot, print_json, write_output


def add_args(p):
    add_robot_args(p)
    p.add_argument("--out", required=True, metavar="CSV", help="write t, q_i, qd_i, qdd_i (1-based) here")
    p.add_argument("--harmonics", type=int, default=5, help="harmonics per joint (default 5)")
    p.add_argument("--period", type=float, default=10.0, help="period in s (default 10)")
    p.add_argument("--rate", type=float, default=500.0, help="samples per second in the CSV (default 500)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--starts", type=int, default=3, help="optimisations from random starts (default 3)")
    p.add_argument("--samples", type=int, default=None,
                   help="points per period the condition number is optimised over (default: 3 per base "
                        "parameter and joint, at least 40)")
    p.add_argument("--max-velocity", type=float, default=None, metavar="V",
                   help="cap on every joint speed (default: the joint's velocity limit, or 1 where none)")
    p.add_argument("--max-acceleration", type=float, default=5.0, metavar="A",
                   help="cap on every joint acceleration (default 5 rad/s^2 or m/s^2)")
    p.add_argument("--no-friction", action="store_true", help="leave the friction columns out of the criterion")
    p.add_argument("--no-rotor", action="store_true", help="leave the rotor inertia columns out of the criterion")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value (repeatable)")
    p.add_argument("--force", action="store_true", help="replace the --out file even if symkin did not write it")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from ..identification.data import write_csv
    from ..identification.excitation import excite
    if not args.out.lower().endswith(".csv"):
        raise UserError(f"--out {args.out!r}: the trajectory is a CSV file (name it .csv)")
    check_output_file(args.out, kind="excite", force=args.force)
    for name in ("harmonics", "starts"):
        if getattr(args, name) < 1:
            raise UserError(f"--{name}: must be at least 1")
    for name in ("period", "rate", "max_acceleration"):
        if not getattr(args, name) > 0:
            raise UserError(f"--{name.replace('_', '-')}: must be positive")
    if args.max_velocity is not None and not args.max_velocity > 0:
        raise UserError("--max-velocity: must be positive")
    if args.samples is not None and args.samples < 2:
        raise UserError("--samples: must be at least 2")
    if args.period * args.rate > 1e7:
        raise UserError("--period x --rate: more than 10 million samples; lower --rate")
    robot = apply_params(load_robot(args), args.param)
    ex = excite(robot, harmonics=args.harmonics, period=args.period, rate=args.rate, seed=args.seed,
                starts=args.starts, samples=args.samples, max_velocity=args.max_velocity,
                max_acceleration=args.max_acceleration, friction=not args.no_friction, rotor=not args.no_rotor)
    t, q, qd, qdd = ex.sample(args.rate)
    write_output(args.out, "excite", lambda tmp: write_csv(tmp, t, {"q": q, "qd": qd, "qdd": qdd}), force=args.force)
    if args.json:
        print_json({"robot": robot.name, "cond": ex.cond, "samples": len(t), "harmonics": ex.harmonics,
                    "period": ex.period, "rate": args.rate, "out": args.out,
                    "coefficients": ex.coefficients.T.tolist()}, "the excitation trajectory")
    else:
        print(f"{robot.name}: cond(Y_b) = {ex.cond:.4g} (unit-norm columns) over {len(t)} samples; "
              f"{ex.harmonics} harmonics, period {ex.period:g} s")
        print(f"wrote {args.out}")
    return 0
