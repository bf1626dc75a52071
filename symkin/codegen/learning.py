"""The JAX and PyTorch targets: ``NAME_jax.py`` and ``NAME_torch.py`` (``--target jax,torch``), and the
same functions in-process (``robot.jax("tau")``, ``robot.torch("tau")``).

Each module holds every exported function as straight-line array code (:mod:`.array_code`) from
the same CasADi SX algorithm the C export is generated from, rendered by
``templates/array_module.py.j2``; it imports ``jax.numpy`` or ``torch`` alone. ``ik`` (an iterative
solver) and ``ik_all`` (closed-form branches, not an SX function) are not written into these
modules: :func:`left_out` names them and export warns.
"""
from __future__ import annotations

import linecache
import math

from ..errors import UserError
from ..quantities import QUANTITIES, link_suffix
from . import catalog
from .array_code import Unsupported, instructions, translate
from .render import render
from ..suggest import QUANTITY_ALIASES, did_you_mean

#: the array targets of ``symkin export --target``
ARRAY_TARGETS = ("jax", "torch")
LIBRARY = {"jax": "JAX", "torch": "PyTorch"}
#: JAX: the functions of these quantities with at least BLOCK_OPS operations go through large batches in
#: blocks on CPU (``_blocked`` in the module). Their XLA:CPU fusions write intermediate arrays to memory
#: (the Panda's rnea_derivatives: ~190 fusions), which a block keeps in the cache: at 100,000 states
#: 1.0-1.7x less CPU time with multi-output fusion on (1.1-1.2x at 10,000). Measured slower in blocks
#: (Panda, CPU time, 100,000 states): M and tau 1.3-2x (one fusion each), C 1.3-1.6x, regressor 1.4-1.5x;
#: aba_derivatives 3.4-3.7x at 10,000 (blocks of 64-256 states alike); qdd, one fused loop since its
#: divisions are the module's _recip, 5x (405 against 47-82 ns per state at 10,000-100,000), so these are
#: not blocked (docs/codegen.md, "Blocks").
BLOCK_QUANTITIES = ("rnea_derivatives",)
BLOCK_OPS = 1200
#: states per block (the module's ``BLOCK``) of a function of up to ~1.4 x BLOCK_REF_OPS operations (1,632,
#: the Panda's qdd when it was blocked); halved for each doubling of the operations beyond (:func:`block_shift`), so that a
#: block's intermediate arrays take about the same cache: the Panda's rnea_derivatives (4,340 operations)
#: 128 states (measured: 1.2x less CPU time than 256 at 10,000 states, the same at 100,000)
BLOCK_STATES = 256
BLOCK_REF_OPS = 1632
#: batches of fewer states go in one piece (the module's ``BLOCK_MIN``): at 1,000 Panda states one piece
#: was faster for rnea_derivatives (CPU time 1,255-1,688 against 1,593-1,903 ns per state in blocks of
#: 128); at 10,000 blocks won
BLOCK_MIN_STATES = 1024


def block_shift(n_ops: int) -> int:
    """``BLOCK >> block_shift(n_ops)`` states per block for a function of ``n_ops`` operations: log2 of its
    size over BLOCK_REF_OPS, rounded, at least 0."""
    return max(0, round(math.log2(n_ops / BLOCK_REF_OPS)))


#: the functions these targets leave out, and why
NOT_ARRAY_CODE = {
    "ik": "an iterative solver (Newton steps until converged), not one straight-line algorithm",
    "ik_all": "closed-form branches with per-solution checks and de-duplication, not an SX function",
}


def module_name(name: str, backend: str) -> str:
    return f"{name}_{backend}"


def left_out(functions) -> list:
    """``[(function, why)]`` of the requested functions the array targets do not hold."""
    return [(f, NOT_ARRAY_CODE[f]) for f in functions if f in NOT_ARRAY_CODE]


def _shape(shape):
    items = [str(d) for d in shape]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def _tuple(items):
    return "(" + ", ".join(repr(x) for x in items) + ("," if len(items) == 1 else "") + ")"


def function_context(e: catalog.Exported, backend: str, program=None) -> dict:
    """The template context of one exported function (its array code for ``backend``; ``program``: its
    :func:`.array_code.instructions`, when already read)."""
    in_names = list(e.in_names)
    try:
        program = program if program is not None else instructions(e.c_function(e.key))
        code = translate(program, backend, in_names)
    except Unsupported as exc:
        raise UserError(f"function {e.key!r}: instruction {exc} has no {LIBRARY[backend]} translation") from None
    outputs = []
    for o, entries in zip(e.outputs, code.outputs):
        outputs.append(dict(name=f"out_{o.name}", shape_py=_shape(o.shape), entries=entries))
    if len(outputs) == 1:
        returns = f"{e.out_name}, shape batch + {_shape(e.out_shape)}"
        ret = outputs[0]["name"]
    else:
        returns = (f"({', '.join(o.name for o in e.outputs)}), shapes "
                   + ", ".join(f"batch + {_shape(o.shape)}" for o in e.outputs))
        ret = "(" + ", ".join(o["name"] for o in outputs) + ")"
    return dict(key=e.key, in_names=in_names, in_names_py=_tuple(in_names), in_sizes_py=_tuple(list(e.in_sizes)),
                out_names_py=_tuple([o.name for o in e.outputs]),
                out_shapes_py="(" + ", ".join(_shape(o.shape) for o in e.outputs) + ("," if len(e.outputs) == 1 else "") + ")",
                signature=f"{e.key}({', '.join(in_names)})", returns=returns, summary=e.summary,
                lines=code.lines, outputs=outputs, return_expr=ret, ops=code.n_ops,
                blocked=backend == "jax" and e.quantity in BLOCK_QUANTITIES and code.n_ops >= BLOCK_OPS,
                block_shift=block_shift(code.n_ops))


def dispatch_context(ctx, functions) -> list:
    """``fk(q, link=)``, ``jacobian(q, frame=, link=)``, ``jacobian_dot(q, qd, frame=, link=)`` over the
    exported per-frame and per-tip functions (only those whose every target was exported)."""
    keys = {f["key"]: f for f in functions}
    tips, suffixes = ctx["tips"], ctx["tip_suffixes"]
    several = len(tips) > 1
    p = ["p"] if ctx["param_names"] else []
    out = []
    for base, frames in (("fk", False), ("jacobian", True), ("jacobian_dot", True)):
        inputs = ["q"] + (["qd"] if base == "jacobian_dot" else []) + p
        per_tip = {}
        for tip, suffix in zip(tips, suffixes if several else [""] * len(tips)):
            if frames:
                table = {fr: f"{base}_{fr}{suffix}" for fr in catalog.FRAMES}
                if all(k in keys for k in table.values()):
                    per_tip[tip] = "{" + ", ".join(f"{fr!r}: {k}" for fr, k in table.items()) + "}"
            elif several and f"{base}{suffix}" in keys:
                per_tip[tip] = f"{base}{suffix}"
        if not per_tip:
            continue
        table = ("{" + ", ".join(f"{t!r}: {v}" for t, v in per_tip.items()) + "}") if several else next(iter(per_tip.values()))
        params = inputs + (['frame="base"'] if frames else []) + (["link=None"] if several else [])
        what = {"fk": "the 4 x 4 pose of the tool frame in the world frame",
                "jacobian": f"the 6 x {ctx['n']} Jacobian of the tool frame, rows [v; w]",
                "jacobian_dot": f"the time derivative of the 6 x {ctx['n']} Jacobian"}[base]
        call = ", ".join(inputs)
        doc_line = f"{base}({', '.join(params)})" + (": frame is \"base\", \"space\" or \"body\"" if frames else "") + \
            (": link is one of `tips`" if several else "")
        out.append(dict(name=base, params=", ".join(params), table=table, links=several, frames=frames,
                        default_link=None, args=call, doc_line=doc_line,
                        doc=f"{doc_line}: {what} (frame base: velocity of its origin in the base frame, "
                            f"Pinocchio LOCAL_WORLD_ALIGNED; space: WORLD; body: LOCAL)." if frames else
                        f"{doc_line}: {what}."))
    return out


def render_array_modules(ctx, exported, backends) -> dict:
    """``{NAME_<backend>.py: text}`` for each backend of ``backends`` (``ctx``: the export's context)."""
    files = {}
    programs = {}                   # key -> its SX algorithm, read from CasADi once for every backend
    for e in exported:
        try:
            programs[e.key] = instructions(e.c_function(e.key))
        except Unsupported:
            programs[e.key] = None  # function_context names the function and the instruction
    for backend in backends:
        functions = [function_context(e, backend, programs[e.key]) for e in exported]
        module = module_name(ctx["name"], backend)
        files[f"{module}.py"] = render(
            "array_module.py.j2", "hash", backend=backend, library=LIBRARY[backend], module=module,
            functions=functions, dispatch=dispatch_context(ctx, functions), block=BLOCK_STATES,
            block_min=BLOCK_MIN_STATES,
            blocked_names=", ".join(f["key"] for f in functions if f["blocked"]) or "none here", **ctx)
    return files


# ----------------------------------------------------------------------------- in-process


def array_function(robot, backend: str, quantity: str, **opts):
    """``robot.jax(quantity, **opts)`` / ``robot.torch(...)``: the function of one quantity as the
    generated module's function, compiled in-process (cached on the robot). ``opts`` are those of
    :meth:`Robot.function` (``frame=``, ``link=``, ``friction=``); the free parameters, if any, are the
    last input ``p``."""
    if backend not in ARRAY_TARGETS:
        raise ValueError(f"unknown array backend {backend!r}; pick one of {', '.join(ARRAY_TARGETS)}")
    if quantity in NOT_ARRAY_CODE:
        raise UserError(f"{quantity} has no {LIBRARY[backend]} version: it is {NOT_ARRAY_CODE[quantity]}")
    if quantity not in QUANTITIES:
        raise UserError(f"unknown function {quantity!r}{did_you_mean(quantity, QUANTITIES, QUANTITY_ALIASES)} "
                        f"(pick one of {', '.join(QUANTITIES)})")
    if "friction" in QUANTITIES[quantity].options:
        opts.setdefault("friction", True)
    if "frame" in QUANTITIES[quantity].options:
        opts.setdefault("frame", "base")
    key = ("codegen", "array_function", backend, quantity, tuple(sorted(opts.items())))

    def compute():
        _require(backend)
        link = opts.get("link")
        name = quantity + (f"_{opts['frame']}" if "frame" in opts else "")
        if link is not None and robot.tips != [link]:
            name += link_suffix(robot, link)
        e = catalog._one(robot, quantity, name, allow_params=True, **opts)
        module = module_name(robot.name, backend)
        text = render_array_modules(_context(robot), [e], [backend])[f"{module}.py"]
        filename = f"<symkin {module} {name} {robot.spec_hash[:12]}>"
        linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)   # readable tracebacks
        namespace = {"__name__": f"symkin_generated_{module}"}
        exec(compile(text, filename, "exec"), namespace)     # the generated module's text, never user text
        fn = namespace[name]
        return fn
    return robot.memo.get(key, compute)


def _require(backend):
    try:
        if backend == "jax":
            import jax.numpy  # noqa: F401
        else:
            import torch  # noqa: F401
    except ImportError:
        extra = "jax" if backend == "jax" else "torch"
        raise UserError(f"robot.{backend}(...) needs {LIBRARY[backend]}: pip install 'symkin[{extra}]'") from None


def _context(robot) -> dict:
    from ..version import __version__
    return dict(name=robot.name, robot_name=robot.name, spec_hash=robot.spec_hash, symkin_version=__version__,
                n=robot.n, nq=robot.nq, joint_names=list(robot.joint_names), lower=robot.lower, upper=robot.upper,
                tips=list(robot.tips), tip_suffixes=[link_suffix(robot, t) for t in robot.tips],
                param_names=[str(s) for s in robot.free_parameters])
