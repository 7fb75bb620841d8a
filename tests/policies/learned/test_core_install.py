"""The core install (numpy, no torch, no ``safetensors``, no SB3): the shipped learned model
loads with no trust flag and decides, and a small evaluation grid of the scripted allocators
and the learned one runs, in a fresh interpreter where those packages cannot be imported."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

BLOCK = ("torch", "safetensors", "stable_baselines3", "sb3_contrib")


def run_without_training_packages(code: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter where importing any of BLOCK raises ImportError."""
    prelude = textwrap.dedent(f"""
        import sys

        class Blocker:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in {BLOCK!r}:
                    raise ImportError(f"{{name}} is blocked: the core install has no " + name)
                return None

        sys.meta_path.insert(0, Blocker())
    """)
    return subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_the_shipped_model_and_a_small_grid_run_without_torch(tmp_path):
    code = f"""
        try:
            import torch  # noqa: F401
        except ImportError:
            pass
        else:
            raise AssertionError("torch was not blocked")
        import mrta_env, policies
        from baselines.cli import main
        alloc = policies.make_allocator("learned")
        env = policies.make_env(alloc, num_robots=5, motion="kinematic",
                                task_file=mrta_env.worlds.path("t06_w00"))
        assert policies.rollout(env, alloc, seed=0)["all_tasks_complete"]
        code = main(["evaluate", "--policies", "greedy,hungarian,spatial_queue,auction,learned",
                     "--robots", "5", "--tasks", "6", "--worlds", "1", "--motion", "kinematic",
                     "--backend", "serial", "--no-progress", "--out", {str(tmp_path / "ev")!r}])
        assert code == 0, code
        blocked = [m for m in {BLOCK!r} if m in sys.modules]
        assert not blocked, blocked
        print("ok")
    """
    ran = run_without_training_packages(code, ROOT)
    assert ran.returncode == 0 and ran.stdout.strip().endswith("ok"), ran.stderr[-3000:]
    runs = (tmp_path / "ev" / "runs.csv").read_text().splitlines()
    assert len(runs) == 1 + 5  # a header and one run per allocator


def test_version_1_without_torch_names_the_install(tmp_path):
    code = """
        import policies
        try:
            policies.make_allocator("learned[version=1]")
        except ImportError as e:
            print("refused:", e)
    """
    ran = run_without_training_packages(code, ROOT)
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert "refused:" in ran.stdout and "mrta[train]" in ran.stdout
