"""The layout is the architecture: imports between walkopt's modules form no cycle, and every
package imports only from the packages below it (docs/architecture.md). Imports inside functions and
under ``TYPE_CHECKING`` count: they are dependencies too."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "walkopt"

# Bottom to top: a package may import from its own layer's package and from those listed before it.
LAYERS = (
    "exceptions",
    "config",
    "model",
    "geometry",
    "gait",
    "formulation",
    "solvers",
    "codegen",
    "controllers",
    "simulation",
    "wholebody",
    "viz",
    "analysis",
    "cli",
)
TOP = ("walkopt", "walkopt.__main__")  # the public API and `python -m walkopt` may import anything


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted module name -> file, packages named by their ``__init__.py``."""
    out = {}
    for path in root.rglob("*.py"):
        parts = ("walkopt", *path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The walkopt modules that module ``name`` imports, anywhere in its body."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]

    def resolve(dotted: str) -> str:
        while dotted and dotted not in known:
            dotted = dotted.rpartition(".")[0]
        return dotted

    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {resolve(a.name) for a in node.names if a.name.startswith("walkopt")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, base] if base else parent)
            if base.startswith("walkopt"):
                for a in node.names:  # `from pkg import module` names a module
                    full = f"{base}.{a.name}"
                    found.add(full if full in known else resolve(base))
    return {m for m in found if m and m != name}


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the directed graph ``edges`` as a list of nodes, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        state[node] = 2
        path.pop()
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def layer(module: str) -> int:
    return LAYERS.index(module.split(".")[1])


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_import_parser_sees_imports_inside_functions(tmp_path):
    pkg = tmp_path / "walkopt"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text(
        "def f():\n    from walkopt.sub import b\n    from . import c\n"
    )
    (pkg / "sub" / "b.py").write_text("")
    (pkg / "sub" / "c.py").write_text("")
    known = modules(pkg)
    assert imports("walkopt.sub.a", pkg / "sub" / "a.py", known) == {
        "walkopt.sub.b",
        "walkopt.sub.c",
    }


def test_no_import_cycle():
    assert find_cycle(graph()) is None


def test_every_package_is_in_a_layer():
    units = {m.split(".")[1] for m in modules() if m not in TOP}
    assert units == set(LAYERS), units ^ set(LAYERS)


def test_imports_go_down_the_layers():
    upward = sorted(
        f"{m} -> {d}"
        for m, deps in graph().items()
        if m not in TOP
        for d in deps
        if d != "walkopt" and layer(d) > layer(m)
    )
    assert upward == []


def test_no_private_name_imported_across_modules():
    known = modules()
    private = []
    for name, path in known.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("walkopt"):
                private += [f"{name}: {a.name}" for a in node.names if a.name.startswith("_")]
    assert private == []


def documented_dependencies() -> dict[str, set[str]]:
    """Package -> the packages its paragraph in docs/architecture.md says it may import."""
    text = (ROOT.parent / "docs" / "architecture.md").read_text()
    out = {}
    for para in text.split("\n\n"):
        if para.startswith("**`") and "May import:" in para:
            name = para[3 : para.index("`**")]
            allowed = " ".join(para.split("May import:")[1].split()).rstrip(".")
            out[name] = set() if allowed == "nothing" else {a.strip() for a in allowed.split(",")}
    return out


def test_documented_dependencies():
    documented = documented_dependencies()
    assert set(documented) == set(LAYERS)
    actual: dict[str, set[str]] = {p: set() for p in LAYERS}
    for m, deps in graph().items():
        if m not in TOP:
            actual[m.split(".")[1]] |= {d.split(".")[1] for d in deps if d != "walkopt"}
    undocumented = {p: actual[p] - documented[p] - {p} for p in LAYERS}
    assert {p: d for p, d in undocumented.items() if d} == {}
