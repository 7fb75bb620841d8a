"""Model files and trust: a stable-baselines3 zip is unpickled on load, so **loading a model
runs whatever code its author put in it**. Load only models you made or got from someone you
trust.

To catch a model that changed or was swapped since it was written, every model this library
ships or trains has its SHA-256 recorded beside it, in ``<model>.zip.sha256`` (the format of
``sha256sum``, so ``sha256sum -c model.zip.sha256`` checks it too), and :func:`verify_model`
checks it before anything is unpickled:

- a recorded hash that does not match the file is refused;
- a model with no recorded hash is refused too (a model from elsewhere: look at where it
  came from, then record its hash with ``sha256sum model.zip > model.zip.sha256`` or
  :func:`record_digest`);
- ``trust=True`` (``--trust-model`` on the command line) skips both checks.

Weights in the safetensors format (``.safetensors``, the learned allocator's version 2) are
read without unpickling, so nothing in them can run: such a file loads without a recorded
hash, and only a recorded hash that does not match (a file changed since it was written) is
refused.

A recorded hash proves that the file is the one that was recorded, not that its author is
honest: whoever gives you a model can give you its hash file as well.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["DIGEST_SUFFIX", "SAFE_SUFFIX", "UntrustedModelError", "digest_path", "record_digest",
           "sha256_file", "verify_model"]

DIGEST_SUFFIX = ".sha256"
SAFE_SUFFIX = ".safetensors"  # weights read without unpickling


class UntrustedModelError(ValueError):
    """A model file's recorded SHA-256 is missing or does not match; nothing was loaded."""


def sha256_file(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of a file's bytes, as 64 hex digits."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def digest_path(model: str | os.PathLike[str]) -> Path:
    """Where a model's hash is recorded: ``model.zip`` -> ``model.zip.sha256``."""
    model = Path(model)
    return model.with_name(model.name + DIGEST_SUFFIX)


def record_digest(model: str | os.PathLike[str]) -> Path:
    """Record the SHA-256 of ``model`` beside it (``sha256sum`` format); returns the path."""
    model = Path(model)
    out = digest_path(model)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(f"{sha256_file(model)}  {model.name}\n", encoding="utf-8")
    os.replace(tmp, out)
    return out


def verify_model(model: str | os.PathLike[str], trust: bool = False) -> None:
    """Check ``model`` against its recorded SHA-256 before it is loaded (unpickled).

    Raises :class:`UntrustedModelError` when the record is missing or does not match, unless
    ``trust`` is true; FileNotFoundError when there is no model file."""
    model = Path(model)
    if not model.is_file():
        raise FileNotFoundError(f"no model at {model}")
    if trust:
        return
    record = digest_path(model)
    if model.suffix == SAFE_SUFFIX and not record.is_file():
        return  # read without unpickling: nothing in it can run
    how = ("loading a model unpickles it and can run any code in it; if you trust this "
           "file, pass trust=True (--trust-model)") if model.suffix != SAFE_SUFFIX else \
        ("its weights are not the ones recorded; if you trust this file, pass trust=True "
         "(--trust-model) or record its hash again")
    if not record.is_file():
        raise UntrustedModelError(
            f"{model}: no recorded SHA-256 ({record.name} is missing); {how}, or record its "
            f"hash with: sha256sum {model.name} > {record.name}")
    words = record.read_text(encoding="utf-8", errors="replace").split()
    expected = words[0].lower() if words else ""
    actual = sha256_file(model)
    if expected != actual:
        raise UntrustedModelError(
            f"{model}: SHA-256 {actual[:16]}... does not match the recorded "
            f"{expected[:16] or '(empty)'}... in {record.name}: the file changed since it was "
            f"recorded; {how}")
