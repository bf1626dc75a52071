"""``symkin init SPEC.yaml``: write a commented template robot spec to start from (it loads as
written); an existing file is never replaced."""
from __future__ import annotations

import os

from ..errors import UserError
from .options import check_output_file, write_output


def add_args(p):
    p.add_argument("spec", metavar="SPEC.yaml", help="the spec file to create (.yaml or .yml); refused if it exists")


def run(args) -> int:
    from ..io.spec_template import template
    path = args.spec
    check_output_file(path, "SPEC.yaml")
    if not path.lower().endswith((".yaml", ".yml")):
        raise UserError(f"{path!r}: a robot spec is a .yaml or .yml file; name it so")
    if os.path.lexists(path):
        raise UserError(f"{path}: exists; symkin init never replaces a file (remove it, or pick another name)")
    text = template(path)

    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    write_output(path, "init", write, option="SPEC.yaml")
    from .verbosity import wrote
    wrote(path)
    return 0
