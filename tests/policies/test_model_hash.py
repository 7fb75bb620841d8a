"""Model files are unpickled on load, so every model carries a recorded SHA-256 beside it,
checked before loading (issue 11, "Model files"): a mismatch or a missing record is refused
unless the caller says it trusts the file."""

from __future__ import annotations

import hashlib
import shutil

import pytest

pytest.importorskip("sb3_contrib")

import policies  # noqa: E402
from baselines.cli import main as mrta  # noqa: E402
from mrta_env.worlds import path as world_path  # noqa: E402
from policies.learned import DEFAULT_MODEL  # noqa: E402
from policies.learned.trust import (  # noqa: E402
    UntrustedModelError,
    digest_path,
    record_digest,
    verify_model,
)


@pytest.fixture
def stranger(tmp_path):
    """A copy of the shipped model with no recorded hash beside it."""
    path = tmp_path / "stranger.zip"
    shutil.copyfile(DEFAULT_MODEL, path)
    return path


def test_the_shipped_model_has_a_matching_sha256():
    recorded = digest_path(DEFAULT_MODEL).read_text().split()[0]
    assert recorded == hashlib.sha256(DEFAULT_MODEL.read_bytes()).hexdigest()
    verify_model(DEFAULT_MODEL)


def test_a_model_without_a_recorded_hash_is_refused_unless_trusted(stranger):
    with pytest.raises(UntrustedModelError, match=r"stranger\.zip.*no recorded SHA-256"):
        policies.make_allocator("learned", path=stranger)
    assert policies.make_allocator("learned", path=stranger, trust=True).path == stranger


def test_a_model_whose_hash_does_not_match_is_refused_unless_trusted(stranger):
    digest_path(stranger).write_text("0" * 64 + "  stranger.zip\n")
    with pytest.raises(UntrustedModelError, match="does not match"):
        policies.make_allocator("learned", path=stranger)
    policies.make_allocator("learned", path=stranger, trust=True)


def test_recording_the_hash_makes_a_model_loadable(stranger):
    written = record_digest(stranger)
    assert written == digest_path(stranger)
    # sha256sum's format, so that `sha256sum -c` checks it too
    assert written.read_text() == \
        f"{hashlib.sha256(stranger.read_bytes()).hexdigest()}  stranger.zip\n"
    policies.make_allocator("learned", path=stranger)
    with stranger.open("ab") as fh:  # a changed file no longer matches
        fh.write(b"\0")
    with pytest.raises(UntrustedModelError, match="does not match"):
        verify_model(stranger)


def test_mrta_run_refuses_an_unrecorded_model_and_trust_model_lets_it(stranger, capsys):
    world = str(world_path("t06_w00"))
    argv = ["run", "--policy", "learned", "--robots", "5", "--task-file", world,
            "--model", str(stranger), "--json"]
    assert mrta(argv) == 2
    err = capsys.readouterr().err
    assert "--model" in err and "SHA-256" in err and "--trust-model" in err
    assert len(err.strip().splitlines()) == 1
    assert mrta([*argv, "--trust-model"]) == 0


def test_mrta_evaluate_checks_the_model_before_any_run(stranger, tmp_path, capsys):
    out = tmp_path / "ev"
    argv = ["evaluate", "--policies", "learned", "--robots", "5", "--tasks", "6",
            "--worlds", "1", "--model", str(stranger), "--out", str(out), "--no-progress",
            "--jobs", "1"]
    assert mrta(argv) == 2
    assert "SHA-256" in capsys.readouterr().err
    assert not (out / "runs").exists()


def test_resume_refuses_an_unrecorded_checkpoint(stranger, tmp_path, capsys):
    from train.cli import main as train_main

    rc = train_main(["--resume", str(stranger), "--out", str(tmp_path / "r"), "--steps", "1"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "SHA-256" in err and "--trust-model" in err
