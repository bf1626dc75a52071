"""``symkin robots``: the built-in robots, one per line: name, convention, dof."""
from __future__ import annotations

import json


def add_args(p):
    p.add_argument("--json", action="store_true", help="print a JSON list instead")


def run(args) -> int:
    from ..io import builtin_names, load
    rows = []
    for name in builtin_names():
        r = load(name)
        rows.append({"name": name, "convention": r.convention.value, "dof": r.n})
    if args.json:
        print(json.dumps(rows))
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['convention']:<4}  {r['dof']}")
    return 0
