"""The Ray backend on a tiny grid, on a local Ray with 2 CPUs."""

from __future__ import annotations

import pytest

from baselines.grid import GridSpec
from baselines.results import read_csv
from baselines.runner import run_grid

ray = pytest.importorskip("ray")

GRID = GridSpec(policies=("greedy", "hungarian"), robots=(5,), tasks=(6,), worlds=1)


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _rows(path):
    timing = ("wall_time", "cpu_time")
    return sorted(({k: v for k, v in r.items() if k not in timing} for r in read_csv(path)),
                  key=lambda r: r["key"])


def test_ray_backend_gives_the_serial_rows_and_resumes(local_ray, tmp_path, fixed_code):
    res = run_grid(GRID, tmp_path / "ray", jobs=2, backend="ray", progress=False)
    assert (res.total, res.ran, res.failed) == (2, 2, 0)
    assert len(read_csv(res.robots_csv)) == 10
    run_grid(GRID, tmp_path / "serial", jobs=1, backend="serial", progress=False)
    assert _rows(res.runs_csv) == _rows(tmp_path / "serial" / "runs.csv")
    again = run_grid(GRID, tmp_path / "ray", jobs=2, backend="ray", progress=False)
    assert (again.ran, again.skipped) == (0, 2)
