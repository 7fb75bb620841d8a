"""The collection's workers die of SIGTERM whatever handler their parent has: forked workers
inherit the parent's handlers, and a pool's ``terminate`` waits for workers that a caught
SIGTERM would not stop (a CI run once hung so in ``test_same_seed_same_weights``, and later
in this file's first test, when the terminate reached a worker before its initializer had
put SIGTERM's default action back)."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("sb3_contrib")

from train.distill import worker_pool  # noqa: E402


def _sigterm_is_default(_: int) -> bool:
    return signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_collection_workers_keep_sigterms_default_action():
    old = signal.signal(signal.SIGTERM, lambda signum, frame: None)  # caught and ignored
    try:
        with worker_pool(2) as pool:
            assert all(pool.map(_sigterm_is_default, range(4)))
        assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL  # the parent's is back
    finally:
        signal.signal(signal.SIGTERM, old)


def test_a_pool_terminated_at_once_ends_with_sigterm_caught_in_the_parent():
    # terminate right after the fork, before the workers' initializer can have run: with
    # workers forked under the parent's handler some iteration hung for good
    script = textwrap.dedent("""
        import signal
        from train.distill import worker_pool
        signal.signal(signal.SIGTERM, lambda signum, frame: None)
        for _ in range(20):
            pool = worker_pool(2)
            pool.terminate()
            pool.join()
        print("ended")
    """)
    try:
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             timeout=120)
    except subprocess.TimeoutExpired as e:  # pragma: no cover - the failure this guards
        raise AssertionError("a pool terminated at once never ended") from e
    assert out.returncode == 0 and out.stdout.strip() == "ended", out.stderr
