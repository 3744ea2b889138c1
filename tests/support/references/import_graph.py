"""The package's import graph read from compiled bytecode — every ``IMPORT_NAME`` in every code
object, module level and inside functions — independently of the ``ast`` reader that the study's
code fingerprint uses (``tmflutter.study.fingerprint``)."""

import dis
from pathlib import Path

PACKAGE = "tmflutter"

# Bottom first; a module belongs to the layer of its longest matching name.  An import may point to
# the same layer (then the graph must stay acyclic) or below, never above.
LAYERS = (
    # workers: the worker pools' plumbing (standard library, threadpoolctl), shared by identify and study
    ("tmflutter", "tmflutter.errors", "tmflutter.units", "tmflutter.limits", "tmflutter.workers"),
    ("tmflutter.present",),  # drawing and progress bars: nothing of the science, so a result's .plot() imports it
    ("tmflutter.conventions",),
    ("tmflutter.derivatives", "tmflutter.modal_fit"),  # numpy only: fits of identified and simulated data
    ("tmflutter.transfer_matrix", "tmflutter.aircraft_model"),
    ("tmflutter.io",),
    ("tmflutter.inputs",),
    ("tmflutter.model",),
    ("tmflutter.identify",),
    ("tmflutter.analysis",),
    ("tmflutter.validation",),
    ("tmflutter.study",),
    ("tmflutter.cli",),
)


def modules(package_dir: Path) -> dict[str, Path]:
    """Module name → source file of every module of the package in ``package_dir``."""
    out = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = path.relative_to(package_dir.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _code_objects(code):
    yield code
    for const in code.co_consts:
        if hasattr(const, "co_code"):
            yield from _code_objects(const)


def _scan(name: str, path: Path, known: set[str]):
    """The imports of one module — (package module, names taken from it) per import statement,
    ``importlib.import_module("tmflutter…")`` included — and the private attributes it reads from
    package modules it has imported (``from . import x`` then ``x._y``)."""
    is_package = path.name == "__init__.py"
    found, private = [], []
    for code in _code_objects(compile(path.read_text(), str(path), "exec")):
        if "import_module" in code.co_names:
            found += [(c, ()) for c in code.co_consts if isinstance(c, str) and c in known]
        stack, modules, pending, last_module = [], set(), None, False
        for ins in dis.get_instructions(code):
            if ins.opname.startswith("STORE_") and pending is not None:
                modules.add(ins.argval)  # a name bound to an imported package module
            pending = None
            if ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and last_module and str(ins.argval).startswith("_") \
                    and not str(ins.argval).startswith("__"):
                private.append(ins.argval)
            last_module = ins.opname in ("LOAD_GLOBAL", "LOAD_NAME", "LOAD_FAST", "LOAD_DEREF") and \
                ins.argval in modules
            if ins.opname == "LOAD_CONST":
                stack.append(ins.argval)
                continue
            if ins.opname == "IMPORT_NAME" and len(stack) >= 2:
                level, fromlist = stack[-2], stack[-1] or ()
                target = ins.argval
                if level:
                    base = name.split(".") if is_package else name.split(".")[:-1]
                    base = base[:len(base) - (level - 1)]
                    target = ".".join(base + ([target] if target else []))
                if target == PACKAGE or target.startswith(PACKAGE + "."):
                    found.append((target, tuple(fromlist)))
                    if not fromlist:
                        pending = target
                    current = target
                else:
                    current = None
            elif ins.opname == "IMPORT_FROM" and current is not None and f"{current}.{ins.argval}" in known:
                pending = f"{current}.{ins.argval}"
            stack = []
    return found, private


def external_imports(package_dir: Path) -> set[str]:
    """Top-level names of every module outside the package that the package imports anywhere."""
    out = set()
    for path in modules(package_dir).values():
        for code in _code_objects(compile(path.read_text(), str(path), "exec")):
            stack = []
            for ins in dis.get_instructions(code):
                if ins.opname == "LOAD_CONST":
                    stack.append(ins.argval)
                    continue
                if ins.opname == "IMPORT_NAME" and len(stack) >= 2 and not stack[-2] and ins.argval:
                    top = ins.argval.split(".")[0]
                    if top != PACKAGE:
                        out.add(top)
                stack = []
    return out


def imports(name: str, path: Path, known: set[str]) -> list[tuple[str, tuple[str, ...]]]:
    """(imported package module, names taken from it) for every import of one module."""
    return _scan(name, path, known)[0]


def edges(package_dir: Path) -> dict[str, set[str]]:
    """Module → the package modules it imports (a name imported from a package that is itself a
    module counts as that module)."""
    mods = modules(package_dir)
    known = set(mods)
    graph = {}
    for name, path in mods.items():
        out = set()
        for target, fromlist in imports(name, path, known):
            subs = {f"{target}.{x}" for x in fromlist if f"{target}.{x}" in known}
            if subs and fromlist and all(f"{target}.{x}" in known for x in fromlist):
                out |= subs  # ``from . import dlm``: the module, not its package
            else:
                out |= subs | ({target} if target in known else set())
        out.discard(name)
        graph[name] = out
    return graph


def private_imports(package_dir: Path) -> list[str]:
    """``module imports _name from other`` for every private name imported across modules, and
    ``module reads _name of other`` for a private attribute of an imported package module."""
    mods = modules(package_dir)
    bad = []
    for name, path in mods.items():
        found, private = _scan(name, path, set(mods))
        for target, fromlist in found:
            for x in fromlist:
                if x.startswith("_") and not x.startswith("__") and target != name:
                    bad.append(f"{name} imports {x} from {target}")
        bad += [f"{name} reads {x} of an imported package module" for x in private]
    return bad


def layer(name: str) -> int:
    """The layer of a module: that of the longest name of ``LAYERS`` it is or lies under (the
    package itself, ``tmflutter``, only by its own name)."""
    best, rank = -1, None
    for k, group in enumerate(LAYERS):
        for prefix in group:
            under = name.startswith(prefix + ".") and prefix != PACKAGE
            if (name == prefix or under) and len(prefix) > best:
                best, rank = len(prefix), k
    if rank is None:
        raise KeyError(f"{name} belongs to no layer")
    return rank


def upward_edges(graph: dict[str, set[str]]) -> list[str]:
    return sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets if layer(b) > layer(a))


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def problems(package_dir: Path) -> list[str]:
    """Every upward edge, cycle and cross-module private import of the package."""
    graph = edges(package_dir)
    found = [f"upward import: {e}" for e in upward_edges(graph)]
    found += [f"import cycle: {' <-> '.join(c)}" for c in cycles(graph)]
    found += [f"private name: {p}" for p in private_imports(package_dir)]
    return found


def closure(graph: dict[str, set[str]], entries) -> set[str]:
    """``entries`` and every module they import, transitively, with the packages on the way."""
    seen, todo = set(), list(entries)
    while todo:
        v = todo.pop()
        if v in seen:
            continue
        seen.add(v)
        parts = v.split(".")
        todo.extend(".".join(parts[:k]) for k in range(1, len(parts)))
        todo.extend(graph.get(v, ()))
    return seen
