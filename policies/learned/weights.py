"""Model weights without pickle: the safetensors format, read and written with numpy alone.

A safetensors file is an 8-byte little-endian header length, a JSON header (each tensor's
``dtype``, ``shape`` and ``data_offsets`` into the data block, and an optional
``__metadata__`` of strings) and the raw little-endian tensor bytes. Reading it runs no code
(unlike an SB3 zip, which is unpickled), so the learned allocator's shipped and trained
weights load with no trust flag. The files are those of the ``safetensors`` package
(``safetensors.numpy.load_file`` reads what :func:`save_weights` writes, and the other way
round; a test checks both when the package is installed), but the package is not needed.

:func:`load_weights` refuses, with a :class:`WeightsError` naming the file, anything that is
not a well-formed file: a short or oversized header, JSON that is not an object, an unknown
dtype, offsets that do not tile the data block exactly, a shape whose size does not match its
bytes, non-finite values. A file whose recorded SHA-256 (``<file>.sha256``, written by
training and shipping) does not match is refused too, before it is parsed
(:func:`policies.learned.trust.verify_model`).
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["MAX_HEADER_BYTES", "WeightsError", "load_weights", "save_weights"]

MAX_HEADER_BYTES = 1 << 24  # a header larger than 16 MiB is not one of ours
_DTYPES = {"F32": np.dtype("<f4"), "F64": np.dtype("<f8"), "I64": np.dtype("<i8"),
           "I32": np.dtype("<i4")}
_CODES = {v: k for k, v in _DTYPES.items()}


class WeightsError(ValueError):
    """A weights file that is not a well-formed safetensors file of the expected tensors."""


def save_weights(path: str | os.PathLike[str], tensors: Mapping[str, np.ndarray],
                 metadata: Mapping[str, str] | None = None) -> Path:
    """Write ``tensors`` (name -> array of float32/float64/int32/int64) and ``metadata``
    (str -> str) to ``path`` in the safetensors format (tensors in name order, written to a
    temporary file and renamed, so a reader never sees half a file); returns the path."""
    path = Path(path)
    header: dict[str, object] = {}
    if metadata:
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in metadata.items()):
            raise TypeError("safetensors metadata must map strings to strings")
        header["__metadata__"] = dict(metadata)
    blobs, offset = [], 0
    for name in sorted(tensors):
        arr = np.asarray(tensors[name], order="C")
        dtype = arr.dtype.newbyteorder("<") if arr.dtype.byteorder == ">" else arr.dtype
        code = _CODES.get(np.dtype(dtype).newbyteorder("<"))
        if code is None:
            raise TypeError(f"tensor {name!r}: dtype {arr.dtype} is not one of "
                            f"{', '.join(str(d) for d in _DTYPES.values())}")
        raw = arr.astype(_DTYPES[code], copy=False).tobytes()
        header[name] = {"dtype": code, "shape": list(arr.shape),
                        "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 8)  # the data block starts 8-byte aligned
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(struct.pack("<Q", len(text)))
        fh.write(text)
        for raw in blobs:
            fh.write(raw)
    os.replace(tmp, path)
    return path


def load_weights(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The tensors (name -> read-only array) and metadata of a safetensors file; a
    :class:`WeightsError` naming the file for anything malformed (see the module
    docstring), FileNotFoundError when there is none."""
    path = Path(path)
    data = path.read_bytes()

    def bad(why: str) -> WeightsError:
        return WeightsError(f"{path}: not a valid weights file ({why})")

    if len(data) < 8:
        raise bad(f"{len(data)} bytes, shorter than the 8-byte header length")
    (size,) = struct.unpack("<Q", data[:8])
    if size > MAX_HEADER_BYTES or 8 + size > len(data):
        raise bad(f"header length {size} does not fit the file of {len(data)} bytes")
    try:
        header = json.loads(data[8:8 + size].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise bad(f"header is not JSON: {exc}") from None
    if not isinstance(header, dict):
        raise bad("header is not a JSON object")
    meta = header.pop("__metadata__", {}) or {}
    if not isinstance(meta, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                             for k, v in meta.items()):
        raise bad("__metadata__ is not a map of strings")
    body = memoryview(data)[8 + size:]
    spans = []
    tensors: dict[str, np.ndarray] = {}
    for name, entry in header.items():
        try:
            dtype = _DTYPES[entry["dtype"]]
            shape = tuple(int(s) for s in entry["shape"])
            lo, hi = (int(x) for x in entry["data_offsets"])
        except (KeyError, TypeError, ValueError):
            raise bad(f"tensor {name!r} has no valid dtype, shape and data_offsets "
                      f"(dtypes: {', '.join(_DTYPES)})") from None
        count = int(np.prod(shape)) if shape else 1
        if min(shape, default=0) < 0 or not 0 <= lo <= hi <= len(body) \
                or hi - lo != count * dtype.itemsize:
            raise bad(f"tensor {name!r}: shape {list(shape)} of {entry['dtype']} does not "
                      f"match its bytes {lo}..{hi} of a {len(body)}-byte data block")
        arr = np.reshape(np.frombuffer(body[lo:hi], dtype=dtype), shape)
        if arr.dtype.kind == "f" and not np.isfinite(arr).all():
            raise bad(f"tensor {name!r} holds non-finite values")
        arr.flags.writeable = False
        tensors[name] = arr
        spans.append((lo, hi))
    covered = 0
    for lo, hi in sorted(spans):
        if lo != covered:
            raise bad("tensor data overlaps or leaves gaps")
        covered = hi
    if covered != len(body):
        raise bad(f"{len(body) - covered} bytes after the last tensor")
    return tensors, dict(meta)
