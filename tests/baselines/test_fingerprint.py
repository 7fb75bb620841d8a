"""The code fingerprint in every run key covers every file a run's behaviour depends on."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

from baselines.grid import FINGERPRINT_MODULES, code_fingerprint, fingerprint_files

ROOT = Path(__file__).resolve().parents[2]
# imported by a run but not part of its behaviour: the run's identity (spec, key, seed: the
# key holds the seed and the world's hash itself; the fingerprint and digests in the key),
# the package's docstring, the re-export of the worlds' accessor
IDENTITY_ONLY = {"baselines/__init__.py", "baselines/grid.py", "baselines/fingerprint.py",
                 "baselines/worlds.py"}


def _copy_tree(dest: Path) -> Path:
    for package in ("mrta_env", "policies"):
        shutil.copytree(ROOT / package, dest / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    for module in FINGERPRINT_MODULES:
        (dest / module).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / module, dest / module)
    return dest


def test_a_copy_has_the_same_fingerprint_and_any_change_changes_it(tmp_path):
    copy = _copy_tree(tmp_path / "copy")
    base = code_fingerprint(copy)
    assert base == code_fingerprint(ROOT)
    files = fingerprint_files(copy)
    assert Path("mrta_env/api/features.py") in files  # the learned allocator's features
    assert Path("policies/learned/models/learned.zip") in files
    assert Path("mrta_env/worlds/data/t12_w00.csv") in files
    for rel in files:
        path = copy / rel
        original = path.read_bytes()
        path.write_bytes(original + b"\n")
        try:
            assert code_fingerprint(copy) != base, f"changing {rel} left the fingerprint"
        finally:
            path.write_bytes(original)
    assert code_fingerprint(copy) == base


PROBE = r"""
import json, sys
from pathlib import Path
import baselines.runner as runner
from baselines.grid import named_grid, expand
root = Path(sys.argv[1]).resolve()
names = json.loads(sys.argv[2])
spec = named_grid("small", policies=tuple(names), robots=(5,), tasks=(6,), worlds=1)
for run in expand(spec, code="probe"):
    row, _ = runner.run_one(run)
    assert not row["error"], row["error"]
files = set()
for mod in list(sys.modules.values()):
    f = getattr(mod, "__file__", None)
    if f and Path(f).resolve().is_relative_to(root):
        rel = Path(f).resolve().relative_to(root)
        if rel.parts[0] in ("mrta_env", "policies", "baselines", "train"):
            files.add(rel.as_posix())
print(json.dumps(sorted(files)))
"""


def test_every_module_a_run_imports_is_fingerprinted():
    import policies

    names = list([s.name for s in policies.specs() if s.kind != "learned"])
    try:
        import sb3_contrib  # noqa: F401
        names.append("learned")
    except ImportError:  # pragma: no cover - make test installs the train extra
        pass
    out = subprocess.run([sys.executable, "-c", PROBE, str(ROOT), json.dumps(names)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    imported = set(json.loads(out.stdout.strip().splitlines()[-1]))
    covered = {p.as_posix() for p in fingerprint_files(ROOT)}
    assert "mrta_env/api/features.py" in imported or "learned" not in names
    missing = sorted(imported - covered - IDENTITY_ONLY)
    assert not missing, f"a run imports files the fingerprint ignores: {missing}"
