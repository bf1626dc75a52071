"""``symkin robots``: the built-in robots, one per line: name, convention, dof."""
from __future__ import annotations

from .options import print_json


def add_args(p):
    p.add_argument("--json", action="store_true", help="print a JSON list instead")
    p.add_argument("--details", action="store_true",
                   help="also where each model comes from and how it differs from the well-known models")


def run(args) -> int:
    from ..io.load import builtin_names, builtin_summary
    from ..robots import notes
    rows = []
    for name in builtin_names():
        row = builtin_summary(name)
        if args.details:
            row.update(source=notes.SOURCES.get(name, ""), differences=notes.DIFFERENCES.get(name, []))
        rows.append(row)
    if args.json:
        print_json(rows, "the robot list")
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['convention']:<4}  {r['dof']}")
            if args.details:
                print(f"    {r['source']}")
                for d in r["differences"]:
                    print(f"    differs: {d}")
    return 0
