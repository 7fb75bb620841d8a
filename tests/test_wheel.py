"""The package as users get it: a wheel built from the source files (``python -m build``),
installed into a fresh venv outside the repo, runs the README's env example from another
folder. This proves that the worlds and models ship inside the wheel and that nothing reads
repo paths. Offline: the fresh venv borrows the core dependencies from the test venv's
site-packages (a ``.pth`` line, which leaves out the repo's editable install) and the wheel
goes in with ``--no-deps``."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("build")

ROOT = Path(__file__).resolve().parents[1]


def _source_tree(dest: Path) -> Path:
    """Copy the files git would commit (tracked and new, not ignored) to ``dest``: no stale
    ``build/`` folder can leak into the wheel."""
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "--cached", "--others",
                            "--exclude-standard", "-z"], capture_output=True, check=True,
                           text=True).stdout.split("\0")
    for name in filter(None, files):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    return dest


def _readme_env_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return text.split("<!-- example: env -->\n```python\n", 1)[1].split("```", 1)[0]


def test_wheel_installs_and_runs_the_readme_example_elsewhere(tmp_path):
    src = _source_tree(tmp_path / "src")
    built = subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation",
                            "--outdir", str(tmp_path / "dist"), str(src)],
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stdout[-2000:] + built.stderr[-2000:]
    assert "deprecated" not in (built.stdout + built.stderr).lower()  # the license table
    (wheel,) = (tmp_path / "dist").glob("mrta-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert sum(n.startswith("mrta_env/worlds/data/t") for n in names) == 40
    assert "policies/learned/models/learned.zip" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("METADATA")))
    assert b"License-Expression: MIT" in meta

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig."
                                "get_path('purelib'))"], capture_output=True, text=True,
                               check=True).stdout.strip())
    (site / "borrowed_core_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--disable-pip-version-check", "--python",
                    str(python), "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True)

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "example.py").write_text(
        _readme_env_example() + "print('from', mrta_env.__file__)\n")
    ran = subprocess.run([str(python), "example.py"], cwd=elsewhere, capture_output=True,
                         text=True, timeout=300)
    assert ran.returncode == 0, ran.stderr[-3000:]
    time_line, where = ran.stdout.strip().splitlines()[-2:]
    assert time_line.endswith(" s") and float(time_line.split()[0]) > 0
    assert where.startswith(f"from {site}")  # the installed copy, not the repo
