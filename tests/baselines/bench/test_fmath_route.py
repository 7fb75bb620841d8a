"""``mrta bench fmath-route``: both routes run the same physics episode on a host whose numpy
agrees with the C library, and fmath's functions are put back afterwards."""

from __future__ import annotations

import pytest

from baselines.bench import fmath_route as fr
from mrta_env.sim import fmath


def test_routes_alternate_and_fmath_is_restored(capsys):
    before = fmath.sin, fmath.cos, fmath.arctan2
    assert fr.main(["--repeats", "1"]) == 0
    assert (fmath.sin, fmath.cos, fmath.arctan2) == before
    out = capsys.readouterr().out
    assert out.startswith(f"route picked at import: {fmath.ROUTE}\n")
    assert "numpy: " in out and "libm: " in out and "libm route costs " in out
    if fmath.ROUTE == "numpy":  # the same bits either way: the same episode
        assert out.count("(126.1 s simulated)") == 2


def test_bad_arguments_are_refused():
    with pytest.raises(SystemExit):
        fr.main(["--repeats", "0"])
