"""The python target: ``NAME.py`` (NumPy only) and ``_NAME_ext.c`` (its CPython extension).

``NAME.py`` uses the extension ``_NAME_ext`` (built by ``make python``, at export time)
when it loads for the running Python, else ``libNAME.so`` through ctypes. The extension
exists for speed: ctypes costs ~5 µs per call, the extension well under one.
"""
from __future__ import annotations

from .render import render


#: the docstring's sentence on the keyword-only options of every generated function
BATCH_OPTIONS = ("threads=k splits a batch over k threads (0: one per core), dtype=np.float32 gives float32 "
                 "in and out, out= the array to write into and return")


def python_context(functions, n):
    """Add the Python-facing texts (signature, shapes, docstring) to the function contexts."""
    for f in functions:
        shape = tuple(f["out_shape"])
        f["signature"] = f"{f['key']}({', '.join(f['in_names'])})"
        # CPython reads a builtin's signature from the start of its docstring (inspect.signature)
        f["text_signature"] = (f"{f['key']}($module, {', '.join(f['in_names'])}, *, threads=1, dtype=None, "
                               f"out=None)\n--\n\n")
        f["shape_text"] = _shape(shape)
        f["out_shape_py"] = _shape(shape)
        f["inputs_py"] = "(" + ", ".join(f"({a['size']}, {a['batched']})" for a in f["inputs"]) + \
            ("," if len(f["inputs"]) == 1 else "") + ")"
        shapes = [tuple(o["shape"]) for o in f["outputs"]]
        f["out_shapes_py"] = "(" + ", ".join(_shape(x) for x in shapes) + ("," if len(shapes) == 1 else "") + ")"
        if len(shapes) > 1:
            names = ", ".join(o["name"] for o in f["outputs"])
            f["shape_text"] = ", ".join(_shape(x) for x in shapes)
            f["doc"] = (f"{f['signature']} -> ({names}), shapes {f['shape_text']}; inputs of shape (N, {n}) "
                        f"give each a leading axis N.\n\n{f['summary']}.\n\n{BATCH_OPTIONS} (a tuple of "
                        f"{len(shapes)} arrays).")
            continue
        batch = _shape((("N",) + shape))
        f["doc"] = (f"{f['signature']} -> {f['out_name']}, shape {_shape(shape)}; inputs of shape "
                    f"(N, {n}) give shape {batch}.\n\n{f['summary']}.\n\n{BATCH_OPTIONS}.")
    return functions


def _shape(shape):
    items = [str(d) for d in shape]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def links_context(ctx, keys):
    """For a robot with several tips: ``[{name, fk, jacobian: {frame: key}}]`` of its per-tip functions
    (``fk_<tip>``, ``jacobian_<frame>_<tip>``), for ``NAME.fk(q, link=...)``; ``[]`` for one tip."""
    if len(ctx.get("tips", ())) < 2:
        return []
    out = []
    for tip, suffix in zip(ctx["tips"], ctx["tip_suffixes"]):
        jac = {f: f"jacobian_{f}{suffix}" for f in ("base", "space", "body")}
        out.append({"name": tip, "fk": f"fk{suffix}" if f"fk{suffix}" in keys else None,
                    "jacobian": jac if set(jac.values()) <= keys else None})
    return out


def render_python(ctx, ik=None, ik_all=None) -> dict:
    name = ctx["name"]
    keys = {f["key"] for f in ctx["functions"]}
    has_jacobian = {"jacobian_base", "jacobian_space", "jacobian_body"} <= keys
    has_jacobian_dot = {"jacobian_dot_base", "jacobian_dot_space", "jacobian_dot_body"} <= keys
    links = links_context(ctx, keys)
    links_py = render("python_links.py.j2", "hash", links=links, has_fk=any(t["fk"] for t in links),
                      has_jacobian=any(t["jacobian"] for t in links), **ctx) if links else ""
    ext_ik_all = dict(n_free=ik_all["n_free"], max=ik_all["max"]) if ik_all else None
    return {
        f"{name}.py": render("python_module.py.j2", "hash", has_jacobian=has_jacobian, links_py=links_py,
                             has_jacobian_dot=has_jacobian_dot,
                             ik_py=(ik or {}).get("py", ""), ik_all_py=(ik_all or {}).get("py", ""), **ctx),
        f"_{name}_ext.c": render("python_ext.c.j2", "c", ik_all=ext_ik_all, **ctx),
    }
