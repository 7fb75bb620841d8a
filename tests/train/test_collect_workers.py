"""The collection's workers die of SIGTERM whatever handler their parent has: forked workers
inherit the parent's handlers, and the pool's ``terminate`` at the end of a collection waits
for workers that a caught SIGTERM would not stop (a CI run once hung there, in
``test_same_seed_same_weights``, with a worker alive and SIGTERM caught)."""

from __future__ import annotations

import signal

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
    finally:
        signal.signal(signal.SIGTERM, old)
