"""The layering of the packages (design: mrta_env <- policies <- baselines <- train) and of
mrta_env's own subpackages, checked by parsing every import, so that it cannot rot."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mrta_env", "policies", "baselines", "train")
# package -> what it must never import (top-level imports and lazy ones alike)
FORBIDDEN = {
    "mrta_env": ("policies", "baselines", "train"),
    "policies": ("baselines", "train"),
    "baselines": ("train",),
    "train": (),
}
# the one allowed exception: the `mrta` console script imports `train` lazily for `mrta train`
LAZY_ALLOWED = {("baselines/cli.py", "train")}
# mrta_env's subpackages: what each must never import
SUBLAYERS = {
    "mrta_env/config": ("mrta_env.sim", "mrta_env.api", "mrta_env.render", "mrta_env.worlds",
                        "pymunk", "numpy", "gymnasium", "pettingzoo", "pygame"),
    "mrta_env/sim": ("mrta_env.api", "mrta_env.render", "mrta_env.worlds", "gymnasium",
                     "pettingzoo", "pygame"),
    "mrta_env/render": ("mrta_env.api", "gymnasium", "pettingzoo"),
    "mrta_env/worlds": ("mrta_env.api", "mrta_env.render", "gymnasium", "pettingzoo",
                        "pygame"),
    "mrta_env/api": ("pygame",),
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imports(path: Path) -> list[tuple[str, bool]]:
    """(absolute module imported, at module level?) for every import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = _module_name(path)
    if path.name != "__init__.py":
        package = package.rpartition(".")[0]
    top_level = {id(node) for node in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, id(node) in top_level) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((name, id(node) in top_level))
    return out


def sources(folder: str) -> list[Path]:
    return sorted(p for p in (ROOT / folder).rglob("*.py") if "__pycache__" not in p.parts)


def _hits(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


@pytest.mark.parametrize("package", PACKAGES)
def test_packages_import_only_downward(package):
    bad = []
    for path in sources(package):
        rel = path.relative_to(ROOT).as_posix()
        for name, _ in imports(path):
            for other in FORBIDDEN[package]:
                if _hits(name, other) and (rel, other) not in LAZY_ALLOWED:
                    bad.append(f"{rel} imports {name}")
    assert not bad, "imports that run up the layers:\n" + "\n".join(bad)


def test_the_allowed_lazy_import_is_lazy():
    for rel, other in LAZY_ALLOWED:
        for name, top in imports(ROOT / rel):
            assert not (_hits(name, other) and top), f"{rel} imports {name} at module level"


@pytest.mark.parametrize("folder", sorted(SUBLAYERS))
def test_mrta_env_sublayers(folder):
    bad = [f"{p.relative_to(ROOT)} imports {name}" for p in sources(folder)
           for name, _ in imports(p) for banned in SUBLAYERS[folder] if _hits(name, banned)]
    assert not bad, "\n".join(bad)


def test_import_parser_sees_relative_imports():
    found = dict(imports(ROOT / "mrta_env" / "sim" / "physics.py"))
    assert "mrta_env.config" in found and "mrta_env.sim.controller" in found


PATH_REACH = re.compile(r"""/\s*["'](mrta_env|policies|baselines|train)["']""")


@pytest.mark.parametrize("package", PACKAGES)
def test_no_paths_that_reach_into_another_package(package):
    bad = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in sources(package)
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
           if PATH_REACH.search(line)]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", [p for p in PACKAGES if FORBIDDEN[p]])
def test_every_package_docstring_states_its_layer_rule(package):
    """The package's docstring says what it must never import, and says it of every package
    in :data:`FORBIDDEN` (a rule changed in one place and not the other fails here)."""
    doc = ast.get_docstring(ast.parse((ROOT / package / "__init__.py").read_text())) or ""
    rule = doc[doc.find("never"):] if "never" in doc else ""
    missing = [other for other in FORBIDDEN[package] if other not in rule]
    assert not missing, f"{package}/__init__.py does not say it never imports {missing}"


def _module_of(name: str) -> Path | None:
    """The source file of module ``name`` inside the repository (None outside it)."""
    base = ROOT.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def import_graph(packages: tuple[str, ...]) -> dict[str, set[str]]:
    """module -> the modules of ``packages`` it imports (every import statement, at module
    level, inside functions and under ``TYPE_CHECKING`` alike; ``from X import y`` counts as
    an import of ``X.y`` when that is a module, else of ``X``)."""
    graph: dict[str, set[str]] = {}
    for package in packages:
        for path in sources(package):
            me = _module_name(path)
            tree = ast.parse(path.read_text(encoding="utf-8"))
            pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
            edges: set[str] = set()
            for node in ast.walk(tree):
                names: list[str] = []
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom):
                    if node.level:
                        parts = pkg.split(".")
                        base = ".".join(parts[:len(parts) - node.level + 1]
                                        + ([node.module] if node.module else []))
                    else:
                        base = node.module or ""
                    names = [f"{base}.{a.name}" if _module_of(f"{base}.{a.name}") else base
                             for a in node.names]
                edges |= {n for n in names if n.split(".")[0] in packages and _module_of(n)
                          and n != me}
            graph[me] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("package", PACKAGES)
def test_no_two_modules_import_each_other(package):
    """No import loop among the modules of a package, directly or through others, lazy
    imports and ``TYPE_CHECKING`` ones included (a package's ``__init__`` importing its own
    modules is an edge like any other)."""
    found = cycles(import_graph((package,)))
    assert not found, "modules in an import loop: " + "; ".join(" <-> ".join(c) for c in found)


def private_imports(package: str) -> list[str]:
    """``module imports other.name`` for every private name (``_x``, not ``__x__``) that a
    module of ``package`` takes from another module of the repository."""
    out = []
    for path in sources(package):
        me = _module_name(path)
        pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                parts = pkg.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1]
                                + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.split(".")[0] not in PACKAGES or base == me:
                continue
            out += [f"{me} imports {base}.{a.name}" for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")]
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_no_module_takes_private_names_of_another(package):
    found = private_imports(package)
    assert not found, "private names used across modules:\n" + "\n".join(found)
