"""The xacro sandbox: run as ``python -I xacro_child.py`` by :mod:`symkin.io.xacro_files`, never imported.

A ``.xacro`` file is a program (its ``${...}`` and ``$(eval ...)`` are Python expressions), so it is
expanded here, in a process of its own, and not inside symkin:

* ``python -I``: no ``PYTHON*`` variables, no user site, not even this file's folder on ``sys.path``
  -- nothing of symkin is imported; the environment holds only the variables ``--xacro-env`` names;
* resource limits (``setrlimit``): CPU seconds, address space, no core file, and every file write
  beyond the size of the expanded URDF fails (stdout is a temporary file symkin reads);
* an audit hook (``sys.addaudithook``, which cannot be removed) refuses, and records, every attempt
  to start a process (``subprocess``, ``os.system``, ``exec*``, ``spawn*``, ``fork``), to load a
  library (``ctypes``), to open a socket, to import a module not loaded before the hook, to open a
  file for writing, to change the file system (remove, rename, mkdir, chmod, links), to change the
  limits, and to read or list anything outside the allowed folders (the xacro's own folder and the
  ``--xacro-package`` folders);
* unless ``trust`` is set (``--trust-xacro``), each ``${...}`` and ``$(eval ...)`` expression is
  checked before xacro evaluates it: arithmetic, comparisons, literals, property and argument
  references, calls of xacro's ``math``/``xacro``/``python`` functions -- but no attribute starting
  with ``_``, no frame/generator/code attributes, no ``str.format``, and ``python.type`` /
  ``python.vars`` are gone (the known ways out of xacro's own sandbox).

Protocol: one JSON object on stdin (``path``, ``mappings``, ``roots``, ``packages``, ``trust``,
``cpu_s``, ``memory_bytes``, ``output_bytes``); one JSON object on stdout: ``{"urdf": TEXT}`` or
``{"error": LINE, "refused": [WHAT, ...]}``. Its own stderr (xacro's warnings) is not shown.
"""
import json
import os
import sys

try:
    import resource
except ImportError:          # not POSIX: the wall-clock timeout of the parent remains
    resource = None

REFUSED = []


def _limits(cfg):
    if resource is None:
        return
    cpu = int(cfg["cpu_s"])
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    resource.setrlimit(resource.RLIMIT_AS, (int(cfg["memory_bytes"]),) * 2)
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(cfg["output_bytes"]),) * 2)
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


# ------------------------------------------------------------------ the expression check

SAFE_BUILTINS = {"abs", "all", "any", "bool", "complex", "dict", "divmod", "enumerate", "filter", "float",
                 "frozenset", "int", "len", "list", "map", "max", "min", "ord", "pow", "range", "repr",
                 "reversed", "round", "set", "slice", "sorted", "str", "sum", "tuple", "zip", "True", "False",
                 "None", "chr", "hash", "isinstance", "issubclass"}
BAD_ATTRIBUTES = {"format", "format_map", "mro", "type", "vars"}
BAD_PREFIXES = ("_", "gi_", "cr_", "ag_", "f_", "tb_", "co_", "func_")


class Refused(Exception):
    pass


def _brief(text, limit=80):
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit] + "..."


def check_expression(text, refuse_names=()):
    """Refuse (``Refused``) an expression that reaches beyond arithmetic and references."""
    import ast
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        return                                   # xacro reports it as it always does
    allowed = (ast.Expression, ast.Constant, ast.Name, ast.Load, ast.Store, ast.Attribute, ast.BinOp,
               ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call, ast.keyword, ast.Subscript,
               ast.Slice, ast.Tuple, ast.List, ast.Dict, ast.Set, ast.ListComp, ast.SetComp, ast.DictComp,
               ast.GeneratorExp, ast.comprehension, ast.operator, ast.unaryop, ast.boolop, ast.cmpop,
               ast.expr_context, ast.Starred)
    for node in ast.walk(tree):
        if not isinstance(node, allowed):
            raise Refused(f"{type(node).__name__} is not allowed")
        if isinstance(node, ast.Attribute):
            a = node.attr
            if a in BAD_ATTRIBUTES or a.startswith(BAD_PREFIXES):
                raise Refused(f"the attribute .{a} is not allowed")
        if isinstance(node, ast.Name) and (node.id.startswith("_") or node.id in refuse_names):
            raise Refused(f"the name {node.id} is not allowed")
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and "__" in node.value:
            raise Refused("a string holding '__' is not allowed")


def _guard_expressions(xacro):
    import builtins
    from xacro import substitution_args as sa
    python = xacro._global_symbols.get("python")
    if python is not None:
        for name in ("type", "vars"):
            python.pop(name, None)
    original = xacro.safe_eval

    def safe_eval(expr, globals, locals=None):
        try:
            check_expression(expr)
        except Refused as exc:
            REFUSED.append(f"the expression ${{{_brief(expr)}}}: {exc} (--trust-xacro allows it)")
            raise xacro.XacroException(f"refused: {exc} (give --trust-xacro to allow it)") from None
        return original(expr, globals, locals)
    xacro.safe_eval = safe_eval
    unsafe = set(dir(builtins)) - SAFE_BUILTINS
    original_eval = sa._eval

    def eval_arg(s, context):
        try:
            check_expression(s, unsafe)
        except Refused as exc:
            REFUSED.append(f"the expression $(eval {_brief(s)}): {exc} (--trust-xacro allows it)")
            raise sa.SubstitutionException(f"refused: {exc} (give --trust-xacro to allow it)") from None
        return original_eval(s, context)
    sa._eval = eval_arg


# ------------------------------------------------------------------ $(find pkg)

def _packages(xacro, cfg, roots):
    from xacro import substitution_args as sa
    given = dict(cfg["packages"])

    def find(pkg):
        if pkg in given:
            return given[pkg]
        for var, sub in (("AMENT_PREFIX_PATH", "share"), ("ROS_PACKAGE_PATH", "")):
            for prefix in os.environ.get(var, "").split(os.pathsep):
                if prefix:
                    d = os.path.join(prefix, sub, pkg) if sub else os.path.join(prefix, pkg)
                    if os.path.isdir(d):
                        roots.append(os.path.realpath(d))
                        given[pkg] = d
                        return d
        raise sa.SubstitutionException(f"$(find {pkg}): unknown package; give --xacro-package {pkg}=DIR")
    sa._eval_find = find


# ------------------------------------------------------------------ the audit hook

_PROCESS = ("subprocess.", "os.system", "os.exec", "os.spawn", "os.posix_spawn", "os.fork", "os.forkpty",
            "pty.spawn", "os.kill", "os.killpg", "signal.pthread_kill", "os.startfile")
_CHANGE = ("os.remove", "os.unlink", "os.rename", "os.replace", "os.rmdir", "os.mkdir", "os.symlink", "os.link",
           "os.chmod", "os.chown", "os.chflags", "os.lchown", "os.truncate", "os.utime", "os.putenv",
           "os.unsetenv", "os.chdir", "os.mkfifo", "os.mknod", "shutil.", "resource.setrlimit", "resource.prlimit",
           "sys.addaudithook", "ctypes.", "socket.", "mmap.", "os.setxattr", "os.removexattr", "winreg.",
           "sys.setprofile", "sys.settrace", "sys.remote_exec", "webbrowser.", "urllib.", "http.", "ftplib.",
           "smtplib.", "telnetlib.", "imaplib.", "poplib.", "nntplib.", "os.add_dll_directory", "sqlite3.",
           "marshal.loads", "marshal.load", "pickle.find_class", "code.__new__", "function.__new__",
           "cpython.run_", "os.listxattr", "os.getxattr", "fcntl.", "msvcrt.", "_winapi.")
_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND


def _inside(path, roots):
    try:
        real = os.path.realpath(os.fsdecode(path))
    except (TypeError, ValueError):
        return False
    return any(real == r or real.startswith(r.rstrip(os.sep) + os.sep) for r in roots)


SEEN = []          # with "report_events" (tests): the sensitive events the hook allowed


def _install_hook(roots, report):
    loaded = set(sys.modules)

    def refuse(what):
        REFUSED.append(what)
        raise PermissionError(f"symkin's xacro sandbox refused: {what}")

    def hook(event, args):
        check(event, args)
        if report and (event in ("open", "os.listdir", "os.scandir", "import") or event.startswith(_PROCESS)):
            first = args[0] if args else None            # allowed (check did not raise)
            SEEN.append([event, first if isinstance(first, (str, int)) else repr(first)[:200]])

    def check(event, args):
        if event == "open":
            path, mode, flags = (list(args) + [None, None, None])[:3]
            if isinstance(path, int):
                return
            writing = (isinstance(mode, str) and any(c in mode for c in "wax+")) or \
                (isinstance(flags, int) and flags & _WRITE_FLAGS)
            if writing:
                refuse(f"writing the file {os.fsdecode(path)}")
            if not _inside(path, roots):
                refuse(f"reading {os.fsdecode(path)} (outside the xacro's folder and the --xacro-package folders)")
        elif event in ("os.listdir", "os.scandir", "glob.glob", "glob.glob/2"):
            path = args[0] if args else "."
            if isinstance(path, int) or path is None:
                path = "."
            if not _inside(path or ".", roots):
                refuse(f"listing {os.fsdecode(path)} (outside the xacro's folder and the --xacro-package folders)")
        elif event == "import":
            name = args[0] if args else ""
            if name not in loaded and not str(name).startswith("encodings."):
                refuse(f"importing the module {name}")
        elif event.startswith(_PROCESS):
            refuse(f"running a command or process ({event})")
        elif event.startswith(_CHANGE):
            refuse(f"{event}")
    sys.addaudithook(hook)


# ------------------------------------------------------------------ main

def main():
    cfg = json.loads(sys.stdin.read())
    _limits(cfg)
    out = sys.stdout
    try:
        import xml.dom.expatbuilder  # noqa: F401  (minidom imports it lazily)
        import xml.dom.minidom  # noqa: F401
        import xacro
        from xacro import substitution_args  # noqa: F401
        try:
            import yaml  # noqa: F401      (xacro.load_yaml imports it lazily)
        except ImportError:
            pass
        import encodings.latin_1  # noqa: F401
        import encodings.ascii  # noqa: F401
    except ImportError as exc:
        out.write(json.dumps({"error": f"the xacro package cannot be imported: {exc}", "refused": []}))
        return
    roots = [os.path.realpath(r) for r in cfg["roots"]]
    _packages(xacro, cfg, roots)
    if not cfg["trust"]:
        _guard_expressions(xacro)
    _install_hook(roots, bool(cfg.get("report_events")))
    try:
        doc = xacro.process_file(cfg["path"], mappings=cfg["mappings"])
        text = doc.toxml()
        result = {"urdf": text}
    except BaseException as exc:     # xacro raises XacroException, XML, OS errors, MemoryError, ...
        msg = " ".join(str(exc).split()) or type(exc).__name__
        result = {"error": msg}
    result["refused"] = list(REFUSED)
    if cfg.get("report_events"):
        result["events"] = [list(e) for e in SEEN]
    if "urdf" in result and REFUSED:
        del result["urdf"]
        result["error"] = "refused"
    try:
        out.write(json.dumps(result))
        out.flush()
    except OSError:
        os._exit(3)


if __name__ == "__main__":
    main()
