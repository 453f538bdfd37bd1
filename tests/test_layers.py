"""The package's import graph: layers that import one way, no cycles, no private names across
modules, and no function over 120 lines. Read from the source with `ast` (nothing is imported)."""

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "jaxcontact"

# Lowest first: a module may import from its own layer and those before it, never after.
LAYERS = (
    "_util",
    "_physics",
    "_scaling",
    "_solve",
    "_master",
    "_collide",
    "_inference",
    "lammps",
    "_apps",
    "_cli",
)
# The one import allowed to close a cycle, function-local and documented there.
ALLOWED_CYCLE = {("jaxcontact._physics.models", "jaxcontact._master.inverse")}


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _resolve(importer: str, node: ast.ImportFrom | ast.Import) -> list[tuple[str, str | None]]:
    """(module, imported name or None) for each package module an import statement names."""
    if isinstance(node, ast.Import):
        return [(a.name, None) for a in node.names if a.name in MODULES]
    package = importer if MODULES[importer].name == "__init__.py" else importer.rsplit(".", 1)[0]
    if node.level:
        base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    out = []
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        if sub in MODULES:
            out.append((sub, None))
        elif target in MODULES:
            out.append((target, alias.name))
    return out


def _imports():
    """{module: [(target, name, function-local?)]} over the package."""
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = {id(n) for n in tree.body}
        edges = []
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target, imported in _resolve(name, node):
                    if target != name:
                        edges.append((target, imported, id(node) not in top))
        graph[name] = edges
    return graph


GRAPH = _imports()


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def _reaches(src: str, dst: str, local_too: bool) -> bool:
    todo, seen = [src], set()
    while todo:
        n = todo.pop()
        if n == dst:
            return True
        if n in seen:
            continue
        seen.add(n)
        for target, _, local in GRAPH.get(n, ()):
            is_parent = n.startswith(target + ".") or target.startswith(n + ".") or target == "jaxcontact"
            if (local_too or not local) and not is_parent:
                todo.append(target)
    return False


def test_the_graph_was_read():
    assert len(MODULES) > 20 and "jaxcontact._collide" in MODULES
    assert any(t == "jaxcontact._solve.phases" for t, _, _ in GRAPH["jaxcontact._solve.single"])


def test_no_module_level_cycles():
    cycles = [
        (a, t)
        for a, edges in GRAPH.items()
        for t, _, local in edges
        if not local and t != "jaxcontact" and not a.startswith(t + ".") and _reaches(t, a, local_too=False)
    ]
    assert cycles == []


def test_at_most_the_documented_cycle_is_closed_by_a_function_local_import():
    closing = {
        (a, t)
        for a, edges in GRAPH.items()
        for t, _, local in edges
        if local and t != "jaxcontact" and _reaches(t, a, local_too=True)
    }
    assert closing <= ALLOWED_CYCLE, closing - ALLOWED_CYCLE


def test_imports_flow_down_the_layers():
    upward = []
    for a, edges in GRAPH.items():
        for t, _, _ in edges:
            la, lt = _layer(a), _layer(t)
            if la is not None and lt is not None and lt > la and (a, t) not in ALLOWED_CYCLE:
                upward.append(f"{a} -> {t}")
    assert upward == []


def test_the_package_does_not_import_itself_by_name():
    """Inside the package, `import jaxcontact` (the public API) would hide the real edges."""
    offenders = [
        a for a, edges in GRAPH.items() if a != "jaxcontact" and any(t == "jaxcontact" for t, _, _ in edges)
    ]
    assert offenders == []


def test_no_private_name_crosses_a_module():
    crossing = [
        f"{a} imports {t}.{n}"
        for a, edges in GRAPH.items()
        for t, n, _ in edges
        if n is not None and n.startswith("_") and not n.startswith("__")
    ]
    assert crossing == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_function_over_120_lines(module):
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    long = [
        f"{n.name} ({n.end_lineno - n.lineno + 1} lines)"
        for n in ast.walk(tree)
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > 120
    ]
    assert long == []
