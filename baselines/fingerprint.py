"""What identifies the code and inputs of a run: the code fingerprint (a hash of every file
a run's behaviour depends on), file hashes and the digest of an allocator's options.

:mod:`baselines.grid` puts these into every run key (and re-exports them), so runs of other
code, other worlds or other options never share a key.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

# what a run's result depends on, besides its world and seed (both in its key): every file of
# these packages, and these modules of baselines (run_one and the row schema)
FINGERPRINT_PACKAGES = ("mrta_env", "policies")
FINGERPRINT_MODULES = ("baselines/runner.py", "baselines/results.py", "baselines/measures.py",
                       "baselines/axes.py")
FINGERPRINT_SUFFIXES = (".py", ".zip", ".json", ".csv", ".safetensors")
# allocator options that do not change a run's result (``trust``: skip a model's hash check)
NOT_IN_KEY = frozenset({"trust"})


def source_root() -> Path:
    """The folder that holds the ``mrta_env``, ``policies`` and ``baselines`` packages (the
    clone, or site-packages for an installed wheel)."""
    import mrta_env

    return Path(mrta_env.__file__).resolve().parents[1]


def fingerprint_files(root: str | os.PathLike[str] | None = None) -> list[Path]:
    """Every file the code fingerprint covers, relative to ``root`` (default
    :func:`source_root`), sorted: the source, model and data files of
    :data:`FINGERPRINT_PACKAGES` and the modules :data:`FINGERPRINT_MODULES`. The learned
    allocator's features live in ``mrta_env`` and its models in ``policies``, so every file a
    run's behaviour depends on is among them (a test checks this against what a run
    imports)."""
    base = source_root() if root is None else Path(root)
    files = []
    for package in FINGERPRINT_PACKAGES:
        folder = base / package
        if not folder.is_dir():
            raise FileNotFoundError(f"package folder {folder} not found")
        files += [p.relative_to(base) for p in folder.rglob("*")
                  if p.is_file() and p.suffix in FINGERPRINT_SUFFIXES
                  and "__pycache__" not in p.parts]
    files += [Path(m) for m in FINGERPRINT_MODULES if (base / m).is_file()]
    return sorted(files)


def code_fingerprint(root: str | os.PathLike[str] | None = None) -> str:
    """SHA-1 (12 hex digits) of the mrta version and of every file of
    :func:`fingerprint_files` (names and bytes): runs of other code get other keys."""
    import mrta_env

    base = source_root() if root is None else Path(root)
    digest = hashlib.sha1(mrta_env.__version__.encode())
    for rel in fingerprint_files(base):
        digest.update(rel.as_posix().encode())
        digest.update((base / rel).read_bytes())
    return digest.hexdigest()[:12]


def file_hash(path: str | os.PathLike[str]) -> str:
    """First 10 hex digits of the SHA-1 of a file's bytes."""
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:10]


def options_digest(options: Mapping[str, Any]) -> str:
    """10 hex digits identifying allocator ``options`` and the content of every file an
    option names (so a retrained model at the same path is a new run); empty for none.
    Options of :data:`NOT_IN_KEY` (``trust``: skip the model's hash check) are left out."""
    options = {k: v for k, v in options.items() if k not in NOT_IN_KEY}
    if not options:
        return ""
    digest = hashlib.sha1(repr(sorted(options.items())).encode())
    for _, value in sorted(options.items()):
        if isinstance(value, (str, os.PathLike)) and Path(value).is_file():
            digest.update(Path(value).read_bytes())
    return digest.hexdigest()[:10]

