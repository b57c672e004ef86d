"""The layering of the packages, read from the source with ``ast`` (nothing is imported).

Every import counts: at module level, inside functions and under ``if TYPE_CHECKING:``.

- no import cycle among the modules of ``app/`` and ``graspcore/``;
- ``graspcore`` never imports viser, ``app``, ``benchmarks`` or ``tests``;
- no benchmark, load-test or latency module inside ``app/`` or ``graspcore/`` (they live in
  ``benchmarks/``).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Container, Iterable, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("app", "graspcore")
TOOLING_WORDS = ("bench", "loadtest", "load_test", "latency", "wsclient", "profile")


def module_files(root: Path = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of the packages."""
    out: dict[str, Path] = {}
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _imported_names(tree: ast.AST, module: str, is_package: bool, known: Container[str] = ()) -> list[str]:
    """Every module name the import statements of ``tree`` name. ``from a import b`` names
    ``a.b`` if that is one of the ``known`` modules, else ``a`` (``b`` is a name defined in it)."""
    names: list[str] = []
    base_parts = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base_parts[: len(base_parts) - (node.level - 1)]
                source = ".".join([*parent, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                names.append(sub if sub in known else source)
    return names


def compiled_modules(root: Path = ROOT, packages: Iterable[str] = PACKAGES) -> set[str]:
    """Dotted names of the compiled extensions (one per ``.pyx`` source); they import no module
    of the packages, so they are leaves of the graph."""
    return {
        ".".join(p.relative_to(root).with_suffix("").parts) for pkg in packages for p in (root / pkg).rglob("*.pyx")
    }


def import_graph(files: Mapping[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules of ``files`` it imports (explicitly; parent packages that Python
    initialises on the way are not edges; ``from pkg import ext`` of a compiled extension is
    an edge to that extension, not to ``pkg``)."""
    graph: dict[str, set[str]] = {}
    known = set(files) | compiled_modules()
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        names = _imported_names(tree, module, path.name == "__init__.py", known)
        graph[module] = {name for name in names if name in files and name != module}
    return graph


def external_imports(files: Mapping[str, Path]) -> dict[str, set[str]]:
    """Module -> top-level names of everything it imports (``viser``, ``app``, ``numpy``...)."""
    out: dict[str, set[str]] = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        names = _imported_names(tree, module, path.name == "__init__.py")
        out[module] = {n.split(".")[0] for n in names if n}
    return out


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


FILES = module_files()


def test_the_graph_sees_the_modules() -> None:
    graph = import_graph(FILES)
    assert {"app.controller", "app.session", "graspcore.analysis", "graspcore.contour"} <= set(graph)
    assert "app.session" in graph["app.controller"] and "graspcore.contour" in graph["graspcore.analysis"]


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.b import B\n")
    (pkg / "b.py").write_text("def f():\n    from . import c\n")
    (pkg / "c.py").write_text("import pkg.a\n")
    files = module_files(tmp_path, ["pkg"])
    assert cycles(import_graph(files)) == [["pkg.a", "pkg.b", "pkg.c"]]


def test_no_import_cycles() -> None:
    found = cycles(import_graph(FILES))
    assert not found, "import cycles (every import counted):\n" + "\n".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("banned", ["viser", "app", "benchmarks", "tests"])
def test_graspcore_imports_no_ui_and_no_tooling(banned: str) -> None:
    ext = external_imports({m: p for m, p in FILES.items() if m.split(".")[0] == "graspcore"})
    offenders = sorted(m for m, names in ext.items() if banned in names)
    assert not offenders, f"graspcore modules importing {banned}: {offenders}"


def test_no_tooling_modules_in_the_shipped_packages() -> None:
    offenders = sorted(m for m in FILES if any(word in m.rsplit(".", 1)[-1].lower() for word in TOOLING_WORDS))
    assert not offenders, f"benchmark, load-test or latency modules belong in benchmarks/: {offenders}"
