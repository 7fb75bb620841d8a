"""Copy a trained model into the folder of shipped models (:data:`policies.learned.MODELS_DIR`,
by default) with its metadata and training curve.

    python -m train.ship RUN_DIR [--model best|final|PATH] [--dest FOLDER]

A run of ``mrta train`` (the set network, :mod:`train.recipe`): writes
``learned_v2.safetensors`` with its SHA-256 in ``learned_v2.safetensors.sha256``,
``learned_v2.json`` (the exact training command, wall time and its split by stage, seed, git
commit, the picked stage and its validation, the weights' SHA-256) and
``learned_v2_curve.png``. A run of the first-generation trainer (:func:`train.train.train`):
``learned.zip``, ``learned.json`` and ``learned_curve.png`` as before (``learned[version=1]``).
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
    """Copy ``run_dir``'s best / final model (or the file at ``model``) into ``dest`` with
    its metadata and curve; returns the metadata. The model must match the SHA-256 training
    recorded beside it unless ``trust``."""
    run = Path(run_dir)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    info = json.loads((run / "run.json").read_text())
    recipe = "best_stage" in info
    suffix = ".safetensors" if recipe else ".zip"
    src = run / f"{model}{suffix}" if model in ("best", "final") else Path(model)
    verify_model(src, trust=trust)  # ship only a model that is what training recorded
    if recipe and src.suffix != ".safetensors":
        raise ValueError(f"{src}: a run of mrta train ships its .safetensors weights")
    stem = "learned_v2" if recipe else "learned"
    meta: dict[str, Any] = {
        "command": info.get("command", ""), "wall_s": info["wall_s"],
        "seed": info["config"]["seed"], "git_commit": info.get("git_commit", "unknown"),
        "config": info["config"], "picked": model, "note": note,
    }
    if recipe:
        meta.update({"ppo_steps": info["ppo_steps"], "timing": info["timing"],
                     "best_stage": info["best_stage"], "parameters": info.get("parameters")})
        if model == "best" and (run / "best.json").is_file():
            meta["validation_best"] = json.loads((run / "best.json").read_text())
    else:
        meta.update({"timesteps": info["timesteps"], "run_timesteps": info["timesteps"],
                     "features": info["config"]["features"]})
        best = run / "best.json"
        if best.is_file():
            meta["validation_best"] = json.loads(best.read_text())
            if model == "best":
                meta["timesteps"] = meta["validation_best"]["timesteps"]
    target = dest / f"{stem}{suffix}"
    shutil.copyfile(src, target)
    record_digest(target)
    meta["sha256"] = sha256_file(target)
    (dest / f"{stem}.json").write_text(json.dumps(meta, indent=2) + "\n")
    from .plot import plot_curve, plot_recipe

    (plot_recipe if recipe else plot_curve)(run, dest / f"{stem}_curve.png")
    return meta


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.ship", description=__doc__)
    p.add_argument("run_dir")
    p.add_argument("--model", default="best", help="best, final or a file path")
    p.add_argument("--dest", default=str(MODELS_DIR),
                   help="folder to write into (default: the shipped models)")
    p.add_argument("--note", default="", help="free text stored in the metadata")
    p.add_argument("--trust-model", action="store_true",
                   help="ship a model whose recorded SHA-256 is missing or differs")
    args = p.parse_args(argv)
    meta = ship(args.run_dir, args.model, args.dest, args.note, trust=args.trust_model)
    print(json.dumps({k: meta.get(k) for k in ("command", "wall_s", "picked", "sha256")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
