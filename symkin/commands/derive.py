"""``symkin derive ROBOT``: the symbolic equations, textbook style (CONTRACT section 3).

Sections (all when none is named): ``--fk`` the joint table, each ``A_i`` and ``T_0^n``;
``--jacobian`` the Jacobian, ``det J`` factored and the singular configurations;
``--dynamics`` ``M``, ``C``, ``g`` and the equations of motion. Formats: ``text`` (Unicode),
``latex`` (a complete document), ``markdown`` (GitHub / MathJax math).

The derivation itself is :mod:`symkin.printing.derivation`; this module reads the arguments.
"""
from __future__ import annotations

import os


from .. import printing as P
from ..cli import UserError, add_robot_args, check_output_file, load_robot, writing
from ..fileio import atomic_path
from ..printing.derivation import Derivation, Options, chop, chop_roundoff, derive  # noqa: F401  (public here too)

FORMATS = ("text", "latex", "markdown")
SUFFIX_FORMAT = {".tex": "latex", ".md": "markdown", ".markdown": "markdown", ".txt": "text"}


def add_args(p):
    add_robot_args(p)
    p.add_argument("--fk", action="store_true", help="the joint table, each A_i and T_0^n")
    p.add_argument("--jacobian", action="store_true", help="the Jacobian, det J and the singular configurations")
    p.add_argument("--dynamics", action="store_true", help="M, C, g and the equations of motion")
    p.add_argument("--base-parameters", action="store_true",
                   help="the base dynamic parameters as combinations of the standard ones (not in the default set)")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="text (default; or from the --out suffix: .tex, .md), latex, markdown")
    p.add_argument("--out", default=None, help="write to FILE (atomically) instead of stdout")
    p.add_argument("--no-shorthand", action="store_true", help="print cos(q_1 + q_2) instead of c_12")
    p.add_argument("--numeric", action="store_true", help="substitute the spec's parameter values")
    p.add_argument("--joint-symbols", choices=("spec", "textbook", "q"), default="spec",
                   help="joint variables as the spec names them (default), as θ_i / d_i by joint type, or q_i")
    p.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                   help="time budget per section for simplification (default 8; each entry gets a "
                        "quarter of it, at least 2)")


def run(args) -> int:
    robot = load_robot(args)
    fmt = args.format
    if args.out:
        check_output_file(args.out)
        suffix = os.path.splitext(args.out)[1].lower()
        if fmt is None and suffix and suffix not in SUFFIX_FORMAT:
            raise UserError(f"--out {args.out!r}: no format for {suffix!r}; name the file "
                            f"{', '.join(SUFFIX_FORMAT)} or give --format")
        fmt = fmt or SUFFIX_FORMAT.get(suffix, "text")
    fmt = fmt or "text"
    sections = [s for s in ("fk", "jacobian", "dynamics") if getattr(args, s)] or \
        ([] if args.base_parameters else ["fk", "jacobian", "dynamics"])
    opts = Options(shorthand=not args.no_shorthand, numeric=args.numeric, joint_symbols=args.joint_symbols)
    if args.budget is not None:
        if not args.budget > 0:
            raise UserError("--budget: must be a positive number of seconds")
        opts.set_budget(args.budget)
    doc, notation = derive(robot, sections, opts)
    if args.base_parameters:
        from ..identification.derivation import blocks
        doc.add(*blocks(robot, numeric=args.numeric))
    out = P.render(doc, notation, fmt)
    if args.out:
        with writing(args.out):
            write_atomic(args.out, out)
    else:
        print(out, end="")
    return 0


def write_atomic(path: str, content: str):
    """Write ``content`` to a temporary file next to ``path``, then rename it into place."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(content)
