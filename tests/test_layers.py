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


@pytest.mark.parametrize("package", PACKAGES)
def test_every_package_says_what_it_is_for_and_may_import(package):
    doc = ast.get_docstring(ast.parse((ROOT / package / "__init__.py").read_text()))
    assert doc and re.search(r"\bimport", doc), f"{package}/__init__.py says nothing of imports"
