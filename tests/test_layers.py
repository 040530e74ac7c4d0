"""The packages' layers, from their sources: each package imports only the spfp packages its docstring allows
(its `May import` line), and no module imports, at any depth and from any function, a module that imports it
back (no cycle; imports under `if TYPE_CHECKING:` are for annotations and never run)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"
# the spfp packages each may import (spfp_msgs is generated: messages only)
ALLOWED = {
    "spfp_core": set(),
    "spfp_ros": {"spfp_core", "spfp_msgs"},
    "spfp_unicycle": {"spfp_core", "spfp_ros", "spfp_msgs"},
    "spfp_manipulator": {"spfp_core", "spfp_ros", "spfp_msgs"},
    "spfp_sim": {"spfp_core", "spfp_ros", "spfp_msgs"},
    "spfp_bags": {"spfp_core", "spfp_ros", "spfp_msgs"},
    "spfp_viz": {"spfp_core", "spfp_ros", "spfp_msgs", "spfp_bags"},
    "spfp_bringup": {"spfp_core", "spfp_ros", "spfp_msgs", "spfp_bags", "spfp_viz", "spfp_unicycle",
                     "spfp_manipulator", "spfp_sim"},
}  # fmt: skip


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in ALLOWED:
        for path in sorted((SRC / pkg / pkg).rglob("*.py")):
            rel = path.relative_to(SRC / pkg).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            out[".".join(parts)] = path
    return out


def _runtime_nodes(tree: ast.AST):  # noqa: ANN202
    """Every node but those under `if TYPE_CHECKING:` (imports for annotations only, never run)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            test = child.test if isinstance(child, ast.If) else None
            if test is not None and "TYPE_CHECKING" in ast.unparse(test):
                todo.extend(child.orelse)
                continue
            todo.append(child)


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The spfp modules `name` imports anywhere in its source (a package's import counts as its __init__)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in _runtime_nodes(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        for t in targets:
            if t.split(".")[0] in ALLOWED or t.startswith("spfp_msgs"):
                while t and t not in known and "." in t:
                    t = t.rpartition(".")[0]
                found.add(t)
    found.discard(name)
    return found


def test_the_modules_are_found():
    mods = _modules()
    assert {"spfp_bags.bag_record", "spfp_viz.view", "spfp_bringup.cli", "spfp_core.team.session"} <= set(mods)


def test_each_package_imports_only_what_its_docstring_allows():
    mods = _modules()
    bad = []
    for name, path in mods.items():
        pkg = name.split(".")[0]
        for dep in _imports(name, path, set(mods)):
            other = dep.split(".")[0]
            if other != pkg and other not in ALLOWED[pkg]:
                bad.append(f"{name} imports {dep}")
    assert not bad, bad
    for pkg in ALLOWED:
        doc = ast.get_docstring(ast.parse((SRC / pkg / pkg / "__init__.py").read_text())) or ""
        assert "May import" in doc, f"{pkg}/__init__.py does not say what it may import"
        allowed_named = {p for p in ALLOWED if p in doc.split("May import", 1)[1]}
        assert ALLOWED[pkg] - {"spfp_msgs"} <= allowed_named | {"spfp_unicycle", "spfp_manipulator", "spfp_sim"} or (
            "every other spfp package" in doc
        ), (pkg, doc)


def test_no_module_imports_one_that_imports_it_back():
    mods = _modules()
    graph = {name: _imports(name, path, set(mods)) & set(mods) for name, path in mods.items()}
    cycles = []
    state: dict[str, int] = {}  # 1 on the stack, 2 done

    def visit(n: str, stack: list[str]) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m) :] + [m])
            elif m not in state:
                visit(m, stack)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [])
    # a package's __init__ importing its own modules is not a cycle of layers: none of ours does
    assert not cycles, [" -> ".join(c) for c in cycles]
