"""``symkin export ROBOT --out DIR [--target c,python,casadi] [--functions ...]``: generated code (docs/codegen.md)."""
from __future__ import annotations

import sys
import time

from ..errors import UserError
from ..names import check_export_name
from .verbosity import say, step
from .options import add_robot_args, apply_params, check_output_path, load_robot
from ..suggest import QUANTITY_ALIASES, did_you_mean


def add_args(p):
    from ..codegen import catalog
    from ..codegen import export as export_module
    add_robot_args(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--target", default=",".join(export_module.TARGETS),
                   help="comma-separated: c, python, casadi, jax, torch (default: c,python,casadi; python needs "
                        "the C library and writes the C sources too; jax and torch write NAME_jax.py / "
                        "NAME_torch.py, array code that needs only JAX or PyTorch)")
    p.add_argument("--functions", default=",".join(catalog.DEFAULT_FUNCTIONS),
                   help=f"comma-separated: {', '.join(catalog.function_names())} "
                        f"(default: {','.join(catalog.DEFAULT_FUNCTIONS)})")
    p.add_argument("--name", default=None, help="prefix of files and C symbols (default: the robot's name)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter without a value in the spec a value (repeatable)")
    p.add_argument("--no-friction", action="store_true",
                   help="export the rigid-body dynamics alone (tau, qdd without the spec's friction)")
    p.add_argument("--no-build", action="store_true", help="write the sources only, do not run make")
    p.add_argument("--cflags", default=None, help="CFLAGS for the build (default: the Makefile's -O3 -Wall -Wextra)")
    p.add_argument("--portable", action="store_true",
                   help="build every batch-kernel variant (AVX-512, AVX2 + FMA, base; each CPU runs the widest it "
                        "has) instead of this machine's alone: for a library that moves to other machines "
                        "(about three times the build time)")
    p.add_argument("--precision", default="double", choices=["double", "single"],
                   help="C number type: double (default) or single (float C for microcontrollers; --target c "
                        "only; accuracy in docs/codegen.md)")
    p.add_argument("--force", action="store_true",
                   help="replace files in DIR that symkin did not write there (default: keep them, with a warning)")
    p.add_argument("--no-wait", action="store_true",
                   help="fail at once when another symkin process is writing to DIR (default: wait for it)")
    p.add_argument("--clean", action="store_true",
                   help="only remove the temporaries an interrupted export left next to DIR; export nothing")


def parse_list(text, allowed, what):
    """The comma-separated names of ``--<what>``, each one of ``allowed``, without repeats."""
    items = [t.strip() for t in str(text).split(",") if t.strip()]
    if not items:
        raise UserError(f"--{what}: give a comma-separated list of {', '.join(allowed)}")
    for t in items:
        if t not in allowed:
            raise UserError(f"--{what}: unknown {what[:-1] if what.endswith('s') else what} {t!r}"
                            f"{did_you_mean(t, allowed, QUANTITY_ALIASES)} (pick from {', '.join(allowed)})")
    return list(dict.fromkeys(items))


def run(args) -> int:
    from ..codegen import catalog
    from ..codegen import export as export_module
    targets = parse_list(args.target, export_module.ALL_TARGETS, "target")
    functions = parse_list(args.functions, catalog.function_names(), "functions")
    if args.clean:
        removed = export_module.clean(args.out)
        print(f"removed {len(removed)} stale temporar{'y' if len(removed) == 1 else 'ies'} of {args.out}"
              + "".join(f"\n  {p}" for p in removed))
        return 0
    check_output_path(args.out)
    if args.name is not None:
        check_export_name(args.name)
    t0 = time.perf_counter()
    robot = load_robot(args)
    robot = apply_params(robot, args.param)
    if args.no_friction:
        robot = robot.without_friction()
    what = "generating" + ("" if args.no_build else " and building")
    with step(f"export: {what} {args.name or robot.name} ({', '.join(targets)}: {len(functions)} functions)"):
        result = export_module.export(robot, args.out, targets=targets, functions=functions, name=args.name,
                                      build=not args.no_build, cflags=args.cflags, force=args.force,
                                      portable=args.portable, wait=not args.no_wait, precision=args.precision)
    total = time.perf_counter() - t0
    line = f"{robot.name}: wrote {len(result.written)} files to {result.out_dir}"
    if result.removed:
        line += f"; removed {len(result.removed)} of an earlier export ({', '.join(result.removed)})"
    if result.built:
        line += f"; built {', '.join(result.built)} ({result.build_seconds:.1f} s of {total:.1f} s)"
    elif result.build_skipped:
        line += f"; not built ({result.build_skipped}): run `make -C {result.out_dir}`"
        print(f"warning: {result.build_skipped}: the library was not built; run `make -C {result.out_dir}`",
              file=sys.stderr)
    say(line)
    width = max((len(key) for key, _ in result.operations), default=0)
    for key, counts in result.operations:          # the cost of each function, from its SX graph
        print(f"  {key:<{width}}  {counts.text()}")
    return 0
