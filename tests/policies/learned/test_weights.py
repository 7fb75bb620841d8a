"""Weights without pickle: safetensors files round-trip, and anything malformed, of the wrong
shape or changed since its hash was recorded is refused with an error naming the file."""

from __future__ import annotations

import json
import struct
from dataclasses import replace

import numpy as np
import pytest

import policies
from policies.learned import SetNet, WeightsError, load_net, load_weights, save_weights
from policies.learned.net import FORMAT, param_shapes
from policies.learned.trust import UntrustedModelError, record_digest

from .helpers import random_net, random_sets


def write_net(path, net):
    meta = {"format": FORMAT, "net": json.dumps(net.cfg.as_dict())}
    params = {k: (v.T if k.endswith(".weight") else v) for k, v in net.w.items()}
    return save_weights(path, params, meta)


def test_round_trip_keeps_every_tensor_and_the_metadata(tmp_path):
    a = {"x": np.arange(6, dtype=np.float32).reshape(2, 3), "n": np.array([1, -2], np.int64),
         "scalar": np.array(3.5)}
    save_weights(tmp_path / "w.safetensors", a, {"note": "hello"})
    got, meta = load_weights(tmp_path / "w.safetensors")
    assert meta == {"note": "hello"} and set(got) == set(a)
    for k in a:
        assert got[k].dtype == a[k].dtype and np.array_equal(got[k], a[k])
        assert not got[k].flags.writeable


def test_the_safetensors_package_reads_our_files_and_we_read_its():
    st = pytest.importorskip("safetensors.numpy")
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        a = {"w": np.random.default_rng(0).normal(size=(4, 5)).astype(np.float32)}
        save_weights(Path(d) / "ours.safetensors", a, {"k": "v"})
        assert np.array_equal(st.load_file(str(Path(d) / "ours.safetensors"))["w"], a["w"])
        st.save_file(a, str(Path(d) / "theirs.safetensors"), metadata={"k": "v"})
        got, meta = load_weights(Path(d) / "theirs.safetensors")
        assert np.array_equal(got["w"], a["w"]) and meta == {"k": "v"}


@pytest.mark.parametrize("damage", ["short", "length", "json", "offsets", "tail", "nan"])
def test_malformed_files_are_refused_naming_the_file(tmp_path, damage):
    path = tmp_path / "bad.safetensors"
    save_weights(path, {"x": np.ones(4, np.float32)})
    raw = bytearray(path.read_bytes())
    (size,) = struct.unpack("<Q", raw[:8])
    if damage == "short":
        raw = raw[:5]
    elif damage == "length":
        raw[:8] = struct.pack("<Q", len(raw) * 2)
    elif damage == "json":
        raw[8] = ord("[")
    elif damage == "offsets":
        raw = raw[:-4]
    elif damage == "tail":
        raw += b"\0\0\0\0"
    else:
        raw[8 + size:8 + size + 4] = struct.pack("<f", float("nan"))
    path.write_bytes(bytes(raw))
    with pytest.raises(WeightsError, match="bad.safetensors"):
        load_weights(path)


def test_weights_of_another_shape_are_refused_naming_the_file(tmp_path):
    net = random_net(width=8)
    path = write_net(tmp_path / "w.safetensors", net)
    tensors, meta = load_weights(path)
    meta["net"] = json.dumps({**net.cfg.as_dict(), "width": 16})  # says 16, holds 8
    save_weights(path, dict(tensors), meta)
    with pytest.raises(WeightsError, match=r"w\.safetensors.*score\.0\.weight has shape"):
        SetNet.load(path)
    save_weights(path, {k: v for k, v in tensors.items() if k != "wait.2.bias"},
                 {**meta, "net": json.dumps(net.cfg.as_dict())})
    with pytest.raises(WeightsError, match=r"w\.safetensors.*missing wait\.2\.bias"):
        SetNet.load(path)
    save_weights(path, dict(tensors), {"format": "something else"})
    with pytest.raises(WeightsError, match="w.safetensors: not a weights file of this network"):
        SetNet.load(path)


def test_task_mixing_blocks_round_trip_and_a_bad_count_is_refused(tmp_path):
    net = random_net(width=8, mix=1)
    assert any(k.startswith("mix0.") for k in net.w)
    path = write_net(tmp_path / "w.safetensors", net)
    back, _ = SetNet.load(path)
    assert back.cfg.mix == 1
    sets = random_sets()
    np.testing.assert_array_equal(back.logits(sets), net.logits(sets))
    # the blocks change the scores: the same weights without them score otherwise
    plain = SetNet(replace(net.cfg, mix=0), {k: v.T if k.endswith(".weight") else v
                                             for k, v in net.w.items()
                                             if not k.startswith("mix")})
    assert not np.allclose(plain.logits(sets), net.logits(sets))
    tensors, meta = load_weights(path)
    for bad in (-1, 1.5, True):
        save_weights(path, dict(tensors), {**meta, "net": json.dumps({**net.cfg.as_dict(),
                                                                      "mix": bad})})
        with pytest.raises(WeightsError, match=r"w\.safetensors: .*mix >= 0"):
            SetNet.load(path)
    save_weights(path, dict(tensors), {**meta, "net": json.dumps({**net.cfg.as_dict(),
                                                                  "mix": 2})})
    with pytest.raises(WeightsError, match=r"w\.safetensors.*missing mix1\.k\.weight"):
        SetNet.load(path)


def test_a_tampered_file_is_refused_and_a_file_without_a_record_loads(tmp_path):
    net = random_net(width=8)
    path = write_net(tmp_path / "w.safetensors", net)
    load_net(path)  # no recorded hash: nothing in a safetensors file can run, it loads
    record_digest(path)
    load_net(path)
    raw = bytearray(path.read_bytes())
    raw[-1] ^= 1  # one bit of one weight
    path.write_bytes(bytes(raw))
    with pytest.raises(UntrustedModelError, match=r"w\.safetensors: SHA-256 .* does not match"):
        load_net(path)
    with pytest.raises(UntrustedModelError):
        policies.make_allocator("learned", path=path)
    load_net(path, trust=True)  # trusted: it is still a well-formed file


def test_the_network_checks_its_parameters():
    net = random_net(width=8)
    params = {k: np.zeros(s, np.float32) for k, s in param_shapes(net.cfg).items()}
    SetNet(net.cfg, params)
    params["extra.bias"] = np.zeros(3, np.float32)
    with pytest.raises(WeightsError, match="unexpected extra.bias"):
        SetNet(net.cfg, params, source="here")
