"""Copy a trained model into the folder of shipped models (:data:`policies.learned.MODELS_DIR`,
by default) with its metadata and training curve.

    python -m train.ship RUN_DIR [--model best|final|PATH] [--dest FOLDER]

Writes ``learned.zip`` with its SHA-256 in ``learned.zip.sha256`` (checked when the model is
loaded, see :mod:`policies.learned.trust`), ``learned.json`` (the exact training command, wall
time, seed, git commit, feature config, the PPO steps of the picked model and of the whole
run, which model was picked and why) and
``learned_curve.png``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main", "ship"]

from policies.learned import MODELS_DIR
from policies.learned.trust import record_digest, sha256_file, verify_model


def ship(run_dir: str | Path, model: str = "best", dest: str | Path = MODELS_DIR,
         note: str = "", trust: bool = False) -> dict[str, Any]:
    """Copy ``run_dir``'s ``best.zip`` / ``final.zip`` (or the zip at ``model``) to
    ``dest/learned.zip`` with ``learned.json`` and ``learned_curve.png``; returns the
    metadata. The model must match the SHA-256 training recorded beside it unless ``trust``
    (a model from an older run, which recorded none)."""
    from .plot import plot_curve

    run = Path(run_dir)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    src = run / f"{model}.zip" if model in ("best", "final") else Path(model)
    info = json.loads((run / "run.json").read_text())
    meta: dict[str, Any] = {
        "command": info.get("command", ""),
        "wall_s": info["wall_s"],
        "timesteps": info["timesteps"],  # PPO steps the model had (set below for best.zip)
        "run_timesteps": info["timesteps"],
        "seed": info["config"]["seed"],
        "git_commit": info.get("git_commit", "unknown"),
        "features": info["config"]["features"],
        "config": info["config"],
        "picked": model,
        "note": note,
    }
    best = run / "best.json"
    if best.is_file():
        meta["validation_best"] = json.loads(best.read_text())
        if model == "best":
            meta["timesteps"] = meta["validation_best"]["timesteps"]
    verify_model(src, trust=trust)  # ship only a model that is what training recorded
    shutil.copyfile(src, dest / "learned.zip")
    record_digest(dest / "learned.zip")
    meta["sha256"] = sha256_file(dest / "learned.zip")
    (dest / "learned.json").write_text(json.dumps(meta, indent=2) + "\n")
    plot_curve(run, dest / "learned_curve.png")
    return meta


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__)
    p.add_argument("run_dir")
    p.add_argument("--model", default="best", help="best, final or a zip path")
    p.add_argument("--dest", default=str(MODELS_DIR),
                   help="folder to write into (default: the shipped models)")
    p.add_argument("--note", default="", help="free text stored in learned.json")
    p.add_argument("--trust-model", action="store_true",
                   help="ship a model whose recorded SHA-256 is missing or differs")
    args = p.parse_args(argv)
    meta = ship(args.run_dir, args.model, args.dest, args.note, trust=args.trust_model)
    print(json.dumps({k: meta[k] for k in ("command", "wall_s", "timesteps", "picked")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
