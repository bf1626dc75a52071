"""``symkin derive ROBOT``: the symbolic equations, textbook style (docs/cli.md).

Sections (all when none is named): the group flags ``--fk``, ``--jacobian``, ``--dynamics`` and
``--section NAME`` (one quantity: ``M``, ``g``, ``T``, ``J``, ...; the registry of
:mod:`symkin.report.sections`, so a new section adds its name and flag here by itself).
Formats: ``text`` (Unicode), ``latex`` (a complete document), ``markdown`` (GitHub / MathJax math),
``json`` (every printed expression as a SymPy string) and ``pdf`` (the LaTeX through pdflatex).

The derivation itself is :mod:`symkin.report.derivation`; this module reads the arguments.
"""
from __future__ import annotations

import argparse
import os
import sys

from ..errors import UserError
from ..limits import MAX_DERIVE_JOINTS, MAX_JOINTS
from ..printing.pipeline import DEFAULT_TERMS
from ..report import sections as registry
from ..report.derivation import Options, derive
from ..report.formats import render
from .options import add_robot_args, check_output_file, load_robot, write_output
from .verbosity import wrote
from ..suggest import did_you_mean

FORMATS = ("text", "latex", "markdown", "json", "pdf")
SUFFIX_FORMAT = {".tex": "latex", ".md": "markdown", ".markdown": "markdown", ".txt": "text", ".json": "json",
                 ".pdf": "pdf"}


def add_args(p):
    add_robot_args(p)
    for group, help_text in registry.GROUPS.items():
        p.add_argument(f"--{group.replace('_', '-')}", action="store_true", dest=f"group_{group}", help=help_text)
    p.add_argument("--section", action="append", default=[], metavar="NAME",
                   help="only this quantity (repeatable, or comma-separated): " + ", ".join(registry.names()))
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="text (default; or from the --out suffix: .tex, .md, .json, .pdf), latex, markdown, json, pdf")
    p.add_argument("--out", default=None, help="write to FILE (atomically) instead of stdout; an existing FILE "
                   "is replaced only when it is an earlier output of symkin derive")
    p.add_argument("--force", action="store_true", help="with --out: replace FILE even if symkin did not write it")
    p.add_argument("--no-shorthand", action="store_true", help="print cos(q_1 + q_2) instead of c_12")
    p.add_argument("--numeric", action="store_true", help="substitute the spec's parameter values")
    p.add_argument("--joint-symbols", choices=("spec", "textbook", "q"), default="spec",
                   help="joint variables as the spec names them (default), as θ_i / d_i by joint type, or q_i")
    p.add_argument("--group-constants", action=argparse.BooleanOptionalAction, default=None,
                   help="name the constant combinations of the dynamics K_1, K_2, ... and list them in a table "
                        "(default: on when the inertial parameters are numbers)")
    p.add_argument("--budget", type=int, default=DEFAULT_TERMS, metavar="TERMS",
                   help=f"size budget in terms (default {DEFAULT_TERMS}): of the expansion of one expression "
                        "and of the printed elements of one quantity")
    p.add_argument("--symbolic-inertia", action="store_true",
                   help="every link's mass m_i, centre of mass (cx_i, cy_i, cz_i) and inertia Ixx_i ... Iyz_i as "
                        "symbols (the spec's numbers are their values)")
    p.add_argument("--no-friction", action="store_true", help="leave the friction out (the rigid-body dynamics)")
    p.add_argument("--christoffel", action="store_true",
                   help="print C through its Christoffel symbols c_ijk (default: C q̇, one line per joint)")
    p.add_argument("--body-only", action="store_true",
                   help="with --format latex: the document's body, no preamble (for Beamer or one's notes)")
    p.add_argument("--element", default=None, metavar="NAME",
                   help="print one matrix element: M_11, C_12, g_2, J_31, T_14, M_1,10 (from 10 joints on)")


def _sections(args):
    chosen = [g for g in registry.GROUPS if getattr(args, f"group_{g}", False)]
    for item in args.section:
        for name in item.split(","):
            name = name.strip()
            try:
                registry.resolve([name])
            except KeyError:
                raise UserError(f"--section {name!r}: unknown section{did_you_mean(name, registry.names())} "
                                f"(sections: {', '.join(registry.names())})") from None
            chosen.append(name)
    return chosen


def _format(args):
    fmt = args.format
    if args.out is not None:
        check_output_file(args.out, kind="derive", force=args.force)   # an empty --out is an error, not stdout
    if args.out:
        suffix = os.path.splitext(args.out)[1].lower()
        if fmt is None and suffix and suffix not in SUFFIX_FORMAT:
            raise UserError(f"--out {args.out!r}: no format for {suffix!r}; name the file "
                            f"{', '.join(SUFFIX_FORMAT)} or give --format")
        fmt = fmt or SUFFIX_FORMAT.get(suffix, "text")
    fmt = fmt or "text"
    if getattr(args, "body_only", False) and fmt != "latex":
        raise UserError(f"--body-only: only with --format latex (not {fmt})")
    if fmt == "pdf":
        from ..report.pdf import require_pdflatex
        if not args.out:
            raise UserError("--format pdf writes a file: give --out FILE.pdf")
        require_pdflatex()
    return fmt


#: the largest --budget accepted, in terms (beyond it one expression could take hours)
MAX_BUDGET = 1_000_000


def run(args) -> int:
    fmt = _format(args)
    chosen = _sections(args)
    if not 0 < args.budget <= MAX_BUDGET:
        raise UserError(f"--budget: must be a number of terms from 1 to {MAX_BUDGET}")
    robot = load_robot(args)
    floating = robot.multi_dof
    if floating:                     # a free-flyer base on 1-DoF limbs prints; other multi-DoF joints do not
        from ..report.floating_base import unsupported
        reason = unsupported(robot)
        if reason:
            raise UserError(reason)
        if args.element is not None:
            raise UserError(f"--element: not for a floating-base robot ({robot.name}); --section M prints M "
                            "in its blocks")
    element = None
    if args.element is not None:
        from ..report.element import parse_element
        element = parse_element(args.element, robot.n)
        chosen = [element.section]
    if args.no_friction:
        robot = robot.without_friction()
    if args.symbolic_inertia:
        robot = robot.with_symbolic_inertia()
    joints = robot.n - 6 if floating else robot.n
    if joints > MAX_DERIVE_JOINTS:
        raise UserError(f"{robot.name} has {joints} joints{' on its floating base' if floating else ''}; symkin derive prints the equations of at most "
                        f"{MAX_DERIVE_JOINTS} (they grow exponentially with the joints; see 'Limits' in "
                        f"docs/spec.md); eval and export handle up to {MAX_JOINTS}")
    from .verbosity import progress as policy_progress
    progress = policy_progress("deriving ")
    opts = Options(shorthand=not args.no_shorthand, numeric=args.numeric, joint_symbols=args.joint_symbols,
                   group_constants=args.group_constants, budget=args.budget, progress=progress,
                   christoffel=args.christoffel)
    try:
        if floating:
            from ..report.floating_base import derive_floating
            result = derive_floating(robot, chosen, opts)
        else:
            result = derive(robot, chosen, opts)
        if element is not None:
            from ..report.element import select_element
            result = select_element(result, element)
        if fmt == "pdf":
            from ..report.pdf import compile_pdf
            data = compile_pdf(render(result.document, result.notation, "latex"))
            write_atomic(args.out, data, force=args.force)
            wrote(args.out)
            return 0
        out = render(result.document, result.notation, fmt, **({"standalone": False} if args.body_only else {}))
    except OverflowError:       # products of the model's numbers beyond a double: never printed as inf/nan
        raise UserError(f"{robot.name}: a number in its equations overflows a double (products of the model's "
                        f"lengths, masses and inertias beyond 1.8e308); nothing printed: give the values in "
                        f"units that keep them moderate") from None
    if args.out:
        write_atomic(args.out, out, force=args.force)
        wrote(args.out)
    else:
        sys.stdout.write(out)
    return 0


def write_atomic(path: str, content, force: bool = False):
    """Write ``content`` (text or bytes) to ``path`` through symkin's output layer: atomically, and an
    existing file only when it is an earlier ``derive`` output (or with ``force``)."""
    mode, kw = ("wb", {}) if isinstance(content, bytes) else ("w", {"encoding": "utf-8"})

    def write(tmp):
        with open(tmp, mode, **kw) as fh:
            fh.write(content)
    write_output(path, "derive", write, force=force)
