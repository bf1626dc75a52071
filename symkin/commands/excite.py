"""``symkin excite ROBOT --out traj.csv [--harmonics K --period T --rate HZ] [--seed S]``: an optimised
excitation trajectory for identification (finite Fourier series, minimum condition number)."""
from __future__ import annotations

import math

from ..errors import UserError
from ..limits import (MAX_EXCITE_SAMPLES, MAX_HARMONICS, MAX_PERIOD, MAX_REGRESSOR_ENTRIES, MAX_SEED, MAX_STARTS,
                      MAX_TRAJECTORY_ROWS)
from .verbosity import step, wrote
from .options import (add_robot_args, apply_params, check_output_file, integer_option, load_robot,
                      number_option, print_json, write_output)

#: the largest --rate, Hz
MAX_RATE = 100_000.0
#: the fewest samples per period
MIN_ROWS = 10


def add_args(p):
    add_robot_args(p)
    p.add_argument("--out", required=True, metavar="CSV", help="write t, q_i, qd_i, qdd_i (1-based) here")
    p.add_argument("--harmonics", type=integer_option, default=5,
                   help=f"harmonics per joint (default 5; at most {MAX_HARMONICS})")
    p.add_argument("--period", type=number_option, default=10.0,
                   help=f"period in s (default 10; at most {MAX_PERIOD:g})")
    p.add_argument("--rate", type=number_option, default=500.0,
                   help=f"samples per second in the CSV (default 500); --period x --rate from {MIN_ROWS} (and "
                        f"2 K + 1) to {MAX_TRAJECTORY_ROWS} samples")
    p.add_argument("--seed", type=integer_option, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--starts", type=integer_option, default=None,
                   help=f"optimisations from random starts (default 6 / joints, at least 1: 3 for two "
                        f"joints, 1 for six; at most {MAX_STARTS})")
    p.add_argument("--samples", type=integer_option, default=None,
                   help="points per period the condition number is optimised over (default: 3 per base "
                        f"parameter and joint, at least 80; at most {MAX_EXCITE_SAMPLES})")
    p.add_argument("--max-velocity", type=number_option, default=None, metavar="V",
                   help="cap on every joint speed (default: the joint's velocity limit, or 1 where none)")
    p.add_argument("--max-acceleration", type=number_option, default=5.0, metavar="A",
                   help="cap on every joint acceleration (default 5 rad/s^2 or m/s^2)")
    p.add_argument("--no-friction", action="store_true", help="leave the friction columns out of the criterion")
    p.add_argument("--no-rotor", action="store_true", help="leave the rotor inertia columns out of the criterion")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value (repeatable)")
    p.add_argument("--force", action="store_true", help="replace the --out file even if symkin did not write it")
    p.add_argument("--json", action="store_true", help="print one JSON object")


#: columns of the regressor per joint (10 inertial, rotor inertia, viscous, Coulomb, offset)
PARAMETERS_PER_JOINT = 14


def check_sizes(args):
    """Every size option within its bound (docs/cli.md, "Bounds"), before anything is allocated."""
    for option, value, high in (("--period", args.period, MAX_PERIOD), ("--rate", args.rate, MAX_RATE),
                                ("--max-acceleration", args.max_acceleration, 1e6),
                                ("--max-velocity", args.max_velocity, 1e6)):
        if value is not None and not (math.isfinite(value) and 0 < value <= high):
            raise UserError(f"--{option.lstrip('-')}: {value:g} must be positive and at most {high:g} "
                            f"(docs/cli.md, 'Bounds')")
    for name, low, high in (("harmonics", 1, MAX_HARMONICS), ("starts", 1, MAX_STARTS),
                            ("samples", 2, MAX_EXCITE_SAMPLES)):
        value = getattr(args, name)
        if value is not None and not low <= value <= high:
            raise UserError(f"--{name} {value}: must be at least {low} and at most {high} (docs/cli.md, 'Bounds')")
    if not 0 <= args.seed <= MAX_SEED:
        raise UserError(f"--seed {args.seed}: must be from 0 to 2^63 - 1")
    rows = round(args.period * args.rate)
    if rows > MAX_TRAJECTORY_ROWS:
        raise UserError(f"--period x --rate: {args.period:g} s at {args.rate:g} Hz is {rows} samples; at most "
                        f"{MAX_TRAJECTORY_ROWS} (docs/cli.md, 'Bounds'): lower --rate")
    need = max(MIN_ROWS, 2 * args.harmonics + 1)
    if rows < need:
        raise UserError(f"--period x --rate: {args.period:g} s at {args.rate:g} Hz is {rows} sample"
                        f"{'' if rows == 1 else 's'} per period; {args.harmonics} harmonics need at least {need} "
                        f"(the rate above twice the highest harmonic's frequency): raise --rate or --period")


def run(args) -> int:
    from ..identification.data import write_csv
    from ..identification.excitation import default_starts, excite
    if not args.out.lower().endswith(".csv"):
        raise UserError(f"--out {args.out!r}: the trajectory is a CSV file (name it .csv)")
    check_output_file(args.out, kind="excite", force=args.force)
    check_sizes(args)
    robot = apply_params(load_robot(args), args.param)
    if robot.multi_dof:
        raise UserError(robot.multi_dof_refusal(
            "symkin excite designs joint trajectories of 1-DoF robots (a floating base moves as the joints and "
            "contacts make it); symkin simulate and identify take a logged trajectory of such a robot"))
    rows = round(args.period * args.rate)
    if rows * robot.n * PARAMETERS_PER_JOINT * robot.n > MAX_REGRESSOR_ENTRIES:
        raise UserError(f"--period x --rate: {rows} samples of {robot.n} joints make a regressor of more than "
                        f"{MAX_REGRESSOR_ENTRIES:.0e} entries (its condition number is computed over all); "
                        f"lower --rate or --period (docs/cli.md, 'Bounds')")
    starts = default_starts(robot.n) if args.starts is None else args.starts
    with step(f"excite: optimising the excitation trajectory ({starts} start{'s' if starts != 1 else ''}, "
              f"{args.harmonics} harmonics)"):
        ex = excite(robot, harmonics=args.harmonics, period=args.period, rate=args.rate, seed=args.seed,
                    starts=starts, samples=args.samples, max_velocity=args.max_velocity,
                    max_acceleration=args.max_acceleration, friction=not args.no_friction, rotor=not args.no_rotor)
    t, q, qd, qdd = ex.sample(args.rate)
    write_output(args.out, "excite", lambda tmp: write_csv(tmp, t, {"q": q, "qd": qd, "qdd": qdd}), force=args.force)
    wrote(args.out, f"{len(t)} samples")
    if args.json:
        print_json({"robot": robot.name, "cond": ex.cond if math.isfinite(ex.cond) else None, "samples": len(t), "harmonics": ex.harmonics,
                    "period": ex.period, "rate": args.rate, "out": args.out,
                    "coefficients": ex.coefficients.T.tolist()}, "the excitation trajectory")
    else:
        cond = f"{ex.cond:.4g}" if math.isfinite(ex.cond) else \
            "infinite (the trajectory does not excite every base parameter: more --harmonics or --samples)"
        print(f"{robot.name}: cond(Y_b) = {cond} (unit-norm columns) over {len(t)} samples; "
              f"{ex.harmonics} harmonics, period {ex.period:g} s")
    return 0
