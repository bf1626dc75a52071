"""``symkin derive ROBOT``: the symbolic equations, textbook style (docs/cli.md).

Sections (all when none is named): ``--fk`` the joint table, each ``A_i`` and ``T_0^n``;
``--jacobian`` the Jacobian, ``det J`` factored and the singular configurations;
``--dynamics`` ``M``, ``C``, ``g`` and the equations of motion. Formats: ``text`` (Unicode),
``latex`` (a complete document), ``markdown`` (GitHub / MathJax math).

The derivation itself is :mod:`symkin.printing.derivation`; this module reads the arguments.
"""
from __future__ import annotations

import os


from .. import printing as P
from ..cli import UserError, add_robot_args, check_finite_option, check_output_file, load_robot, writing
from ..limits import MAX_DERIVE_JOINTS, MAX_JOINTS
from ..output import write_file
from ..printing.derivation import Derivation, Options, chop, chop_roundoff, derive  # noqa: F401  (public here too)

FORMATS = ("text", "latex", "markdown")
SUFFIX_FORMAT = {".tex": "latex", ".md": "markdown", ".markdown": "markdown", ".txt": "text"}


def add_args(p):
    add_robot_args(p)
    p.add_argument("--fk", action="store_true", help="the joint table, each A_i and T_0^n")
    p.add_argument("--jacobian", action="store_true", help="the Jacobian, det J and the singular configurations")
    p.add_argument("--dynamics", action="store_true", help="M, C, g and the equations of motion")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="text (default; or from the --out suffix: .tex, .md), latex, markdown")
    p.add_argument("--out", default=None, help="write to FILE (atomically) instead of stdout; an existing FILE "
                   "is replaced only when it is an earlier output of symkin derive")
    p.add_argument("--force", action="store_true", help="with --out: replace FILE even if symkin did not write it")
    p.add_argument("--no-shorthand", action="store_true", help="print cos(q_1 + q_2) instead of c_12")
    p.add_argument("--numeric", action="store_true", help="substitute the spec's parameter values")
    p.add_argument("--joint-symbols", choices=("spec", "textbook", "q"), default="spec",
                   help="joint variables as the spec names them (default), as θ_i / d_i by joint type, or q_i")
    p.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                   help="time budget per section for simplification (default 8; each entry gets a "
                        "quarter of it, at least 2)")


#: the longest --budget accepted, in seconds (an hour per section)
MAX_BUDGET = 3600.0


def run(args) -> int:
    if args.budget is not None:
        check_finite_option(args.budget, "--budget", low=0, high=MAX_BUDGET, low_open=True)
    if args.out is not None:
        check_output_file(args.out)
    robot = load_robot(args)
    if robot.n > MAX_DERIVE_JOINTS:
        raise UserError(f"{robot.name} has {robot.n} joints; symkin derive prints the equations of at most "
                        f"{MAX_DERIVE_JOINTS} (they grow exponentially with the joints; see 'Limits' in "
                        f"docs/spec.md); eval and export handle up to {MAX_JOINTS}")
    fmt = args.format
    if args.out:
        suffix = os.path.splitext(args.out)[1].lower()
        if fmt is None and suffix and suffix not in SUFFIX_FORMAT:
            raise UserError(f"--out {args.out!r}: no format for {suffix!r}; name the file "
                            f"{', '.join(SUFFIX_FORMAT)} or give --format")
        fmt = fmt or SUFFIX_FORMAT.get(suffix, "text")
    fmt = fmt or "text"
    sections = [s for s in ("fk", "jacobian", "dynamics") if getattr(args, s)] or ["fk", "jacobian", "dynamics"]
    opts = Options(shorthand=not args.no_shorthand, numeric=args.numeric, joint_symbols=args.joint_symbols)
    if args.budget is not None:
        if not args.budget > 0:
            raise UserError("--budget: must be a positive number of seconds")
        opts.set_budget(args.budget)
    doc, notation = derive(robot, sections, opts)
    out = P.render(doc, notation, fmt)
    if args.out:
        with writing(args.out):
            write_text(args.out, out, force=args.force)
    else:
        print(out, end="")
    return 0


def write_text(path: str, content: str, force: bool = False):
    """Write ``content`` to ``path`` through symkin's output layer (atomic; an existing file only
    when it is an earlier ``derive`` output, or with ``force``)."""
    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(content)
    write_file(path, "derive", write, force=force)
