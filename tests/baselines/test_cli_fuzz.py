"""The command line under garbage (issue 35, "The command line"): every option of every
subcommand given every value of a garbage set (negative, zero, NaN, infinities, huge, empty,
text, a repeated list, a file where a folder is expected and the reverse, a missing path)
exits with status 2, one error line and no traceback, before any work starts.

Each call runs in this process (``baselines.cli.main``) with the entry points of the work
replaced by a stub that raises :class:`Started`: a value that got past the checks would
reach one and fail the test. A value that an option legitimately takes (``--jobs`` huge is
capped, ``--out`` a folder for a folder option) is excluded from its garbage set below,
never asserted wrong. The options tested are read from each command's ``--help``, so that
an option added later is fuzzed too (or this test says it is not)."""

from __future__ import annotations

import re

import pytest

from baselines.cli import main
from baselines.worlds import SHIPPED_DIR

WORLD = str(SHIPPED_DIR / "t06_w00.csv")


class Started(BaseException):  # noqa: N818 - not an error: the work began
    """Raised by the stubs of the work's entry points."""


# the entry points of the expensive work of each command: (module, attribute)
WORK = [("baselines.episode", "run_episode"), ("baselines.evaluate", "evaluate_plan"),
        ("baselines.evaluate", "write_outputs"), ("baselines.cli_eval", "generate_worlds"),
        ("mrta_env.api.env", "MRTAParallelEnv.reset"), ("baselines.bench.env", "run"),
        ("baselines.bench.motion", "speed_up"), ("baselines.bench.motion", "large_team"),
        ("baselines.bench.allocators", "measure"), ("baselines.bench.coordination", "compare"),
        ("baselines.bench.fuzz", "fuzz"), ("baselines.scenarios", "run_suite"),
        ("baselines.optimal", "solve"), ("baselines.optimal", "solve_grid"),
        ("baselines.optimal.grid", "refine_grid"),
        ("baselines.optimal.grid", "rebound_grid")]
TRAIN_WORK = [("train.train", "train"), ("train.recipe", "run_recipe")]


def _garbage(tmp) -> dict[str, str]:
    afile = tmp / "afile.txt"
    afile.write_text("not what any option wants\n")
    adir = tmp / "adir"
    adir.mkdir()
    return {"negative": "-1", "zero": "0", "nan": "nan", "inf": "inf", "-inf": "-inf",
            "overflow": "1e400", "huge": "99999999999999999999", "empty": "", "text": "abc",
            "repeated": "5,5", "file": str(afile), "dir": str(adir),
            "missing": str(tmp / "no" / "such"), "under-file": str(afile / "x.csv")}


# garbage that is a good name for a file or folder to write (``-1``, ``abc``, ``5,5``, ...)
NAMES = {"negative", "zero", "nan", "inf", "overflow", "huge", "text", "repeated"}
# command -> (the valid arguments the fuzzed option is added to, {option: garbage kinds it
# legitimately takes}); an option absent from the dict takes none of them. Every --seed
# takes 0; a huge number is a legitimate limit, count or period for many options (a long
# run, not a wrong one)
COMMANDS = {
    "run": (["--policy", "greedy", "--robots", "5", "--task-file", WORLD],
            {"--every": {"huge"}, "--frame-period": {"huge"}}),
    "evaluate": (["--policies", "greedy", "--robots", "5", "--tasks", "6", "--worlds", "1",
                  "--no-progress", "--out", "{tmp}/eval"],
                 {"--jobs": {"huge"}, "--out": {"dir", "missing", *NAMES},
                  "--max-time": {"huge"}, "--radio-loss": {"zero"},
                  "--radio-latency": {"zero", "huge"}, "--radio-range": {"inf", "huge"},
                  "--failures": {"zero"}, "--failure-time": {"zero", "huge"}}),
    "make-worlds": (["--out", "{tmp}/worlds"], {"--out": {"dir", "missing", *NAMES}}),
    "scenarios": (["--kinds", "priorities", "--robots", "5", "--tasks", "12", "--worlds", "1",
                   "--no-progress", "--out", "{tmp}/scen"],
                  {"--out": {"dir", "missing", *NAMES}, "--max-time": {"huge"}}),
    "demo": (["--video", ""], {"--video": {"empty"}, "--every": {"huge"}}),
    "bench env": ([], {"--arena": {"huge"}, "--seed": {"huge"}, "--max-wall": {"huge"},
                       "--repeats": {"huge"}}),
    "bench motion": ([], {"--robots": {"zero"}, "--seed": {"huge"}, "--repeats": {"huge"}}),
    "bench fuzz": ([], {"--episodes": {"huge"}}),
    "optimal": (["--task-file", WORLD, "--robots", "5"],
                {"--speed": {"huge"}, "--dwell": {"zero", "huge"}, "--time-limit": {"huge"},
                 "--work-limit": {"huge"}, "--linearization": {"zero"}, "--cluster": {"huge"}}),
    "optimal --grid": (["--grid", "thesis", "--out", "{tmp}/grid.csv"],
                       {"--out": {"missing", *NAMES}, "--jobs": {"huge"}, "--speed": {"huge"},
                        "--dwell": {"zero", "huge"}, "--time-limit": {"huge"},
                        "--work-limit": {"huge"}}),
    "train": ([], {"--steps": {"zero", "huge"}, "--out": {"dir", "missing", *NAMES},
                   "--max-minutes": {"huge"}, "--eval-every": {"zero", "huge"},
                   "--checkpoint-every": {"zero", "huge"}, "--bc-episodes": {"zero", "huge"},
                   "--batch-size": {"huge"}, "--eval-worlds": {"huge"},
                   "--n-epochs": {"huge"}, "--k-mates": {"zero"}, "--lr": {"huge"},
                   "--ent-coef": {"zero", "huge"}, "--verbose": {"zero"},
                   "--bc-epochs": {"huge"}, "--dagger-rounds": {"zero", "huge"},
                   "--dagger-episodes": {"zero", "huge"}, "--dagger-epochs": {"huge"},
                   "--bc-lr": {"huge"}, "--clip-range": {"huge"},
                   "--wait-biases": {"zero", "huge", "empty"}, "--mix": {"zero"}}),
}
for _, _legit in COMMANDS.values():
    _legit.setdefault("--seed", set()).add("zero")
# options of a command's --help that take no value (flags), or that are not the fuzzed
# mode's (the one-instance and the grid modes of optimal share one parser)
NOT_FUZZED = {
    "optimal": {"--grid", "--out", "--tasks", "--jobs"},
    "optimal --grid": {"--task-file", "--linearization", "--cluster"},
}


def _options(command: str, capsys) -> list[str]:
    """The options of ``command`` that take a value, from its --help."""
    words = command.split()[:2] if command.startswith("bench") else command.split()[:1]
    with pytest.raises(SystemExit):
        main([*words, "--help"])
    text = capsys.readouterr().out
    found = re.findall(r"^\s{2}(?:-\w, )?(--[a-z][a-z-]*)( [A-Z_\[{])?", text, re.M)
    return [opt for opt, value in found if value and opt != "--help"]


def _call(argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    finally:  # also when the work started: nothing of this call may reach the next
        captured = capsys.readouterr()
    return code, captured.out + captured.err


def _stub_work(monkeypatch) -> None:
    import importlib

    def started(*args, **kwargs):
        raise Started()

    targets = list(WORK)
    try:
        import sb3_contrib  # noqa: F401

        targets += TRAIN_WORK
    except ImportError:  # pragma: no cover - make test installs the train extra
        pass
    for module, name in targets:
        owner: object = importlib.import_module(module)
        *path, attr = name.split(".")
        for part in path:  # a class of the module: its method
            owner = getattr(owner, part)
        monkeypatch.setattr(owner, attr, started)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_option_refuses_garbage_in_one_line_before_any_work(command, tmp_path,
                                                                  monkeypatch, capsys):
    if command == "train":
        pytest.importorskip("sb3_contrib")
    monkeypatch.chdir(tmp_path)  # defaults such as out/demo.gif land here
    _stub_work(monkeypatch)
    base, legit = COMMANDS[command]
    base = [a.replace("{tmp}", str(tmp_path)) for a in base]
    words = command.split()[:2] if command.startswith("bench") else command.split()[:1]
    options = [o for o in _options(command, capsys) if o not in NOT_FUZZED.get(command, ())]
    assert options, f"no options found in mrta {command} --help"
    garbage = _garbage(tmp_path)
    failures, calls = [], 0
    for option in options:
        for kind, value in garbage.items():
            if kind in legit.get(option, ()):
                continue
            argv = [*words, *_replace(base, option, value)]
            calls += 1
            try:
                code, out = _call(argv, capsys)
            except Started:
                failures.append(f"{option} {kind} ({value!r}): the work started")
                continue
            lines = [line for line in out.strip().splitlines() if line.strip()]
            if code != 2 or "Traceback" in out or not lines:
                failures.append(f"{option} {kind} ({value!r}): exit {code}: {out[-300:]!r}")
            elif len(said := [ln for ln in lines if not ln.startswith(("usage:", " "))]) != 1:
                failures.append(f"{option} {kind} ({value!r}): more than one error line: "
                                f"{out[-300:]!r}")
            elif option not in said[0]:
                failures.append(f"{option} {kind} ({value!r}): the error does not name "
                                f"{option}: {said[0]!r}")
    assert not failures, f"mrta {command}: {len(failures)} of {calls} calls:\n" + \
        "\n".join(failures)


@pytest.mark.parametrize("what", ["allocators", "coordination"])
def test_the_allocator_benchmarks_refuse_garbage_too(what, tmp_path, capsys, monkeypatch):
    from baselines.bench import allocators, coordination

    def started(*args, **kwargs):
        raise Started()

    monkeypatch.setattr(allocators, "measure", started)
    monkeypatch.setattr(coordination, "compare", started)
    options = _options(f"bench {what}", capsys)
    garbage = _garbage(tmp_path)
    failures = []
    legitimate = {"--seed": {"zero"}}  # every --seed takes 0
    for option in options:
        for kind, value in garbage.items():
            if kind in legitimate.get(option, ()):
                continue
            try:
                code, out = _call(["bench", what, option, value], capsys)
            except Started:
                failures.append(f"{option} {kind}: the work started")
                continue
            if code != 2 or "Traceback" in out or option not in out:
                failures.append(f"{option} {kind}: exit {code}: {out[-200:]!r}")
    assert not failures, "\n".join(failures)


def _replace(base: list[str], option: str, value: str) -> list[str]:
    """``base`` with ``option`` set to ``value`` (replacing its value there, if any)."""
    out = list(base)
    if option in out:
        i = out.index(option)
        out[i + 1] = value
        return out
    return [*out, option, value]


def test_version_prints_the_package_version(capsys):
    from baselines.runner import package_version

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"mrta {package_version()}"


def test_the_scenario_option_of_evaluate_is_fuzzed(capsys):
    # --scenario (issue 34) is read from evaluate's --help like every option, so the garbage
    # fuzz above covers it
    assert "--scenario" in _options("evaluate", capsys)
