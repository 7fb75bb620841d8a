"""The documentation's generated parts: a MkDocs hook (``hooks:`` in ``mkdocs.yml``) that
replaces each marker line ``<!-- mrta:NAME ARG ... -->`` of a page with Markdown made at build
time from the code or from the shipped results, so that no table is typed by hand.

| marker | made from |
|---|---|
| ``actions``, ``observations``, ``features``, ``rewards`` | :mod:`mrta_env.api.tables` |
| ``config SECTION`` | the fields of ``mrta_env.config.SECTION`` (keys, types, defaults) |
| ``system-messages`` | :data:`mrta_env.sim.messages.SYSTEM_KINDS` |
| ``allocators``, ``allocator-messages`` | the registry's specs (:func:`policies.specs`) |
| ``allocator-docs`` | the docstrings of the specs' allocator modules |
| ``worlds`` | the shipped worlds (:mod:`mrta_env.worlds`) |
| ``modules PACKAGE ...`` | each module's docstring (its first sentence) |
| ``changelog`` | ``CHANGELOG.md`` |
| ``help COMMAND ...`` | the ``mrta`` command line's own ``--help`` |
| ``results MOTION`` | :data:`RESULTS_CSV`, a thesis grid's ``runs.csv`` |
| ``results-all``, ``results-conditions`` | the same, and its ``config.json`` |
| ``scale`` | :data:`SCALE_CSV`, the rows of ``mrta bench lookahead-scale --csv`` |

The code tables (:mod:`mrta_env.api.tables`) print the declarations in
``mrta_env/api/spaces.py``, ``observations.py``, ``features.py`` and ``rewards.py``; the env's
docstring gets the same tables at import, and :func:`on_page_content` puts them into the
docstring that mkdocstrings renders from the source.

The results come from ``docs/data/thesis_grid_runs.csv`` and the ``config.json`` beside it
(``thesis_grid_config.json``): copy a new thesis grid's ``runs.csv`` and ``config.json`` there
and rebuild (``make docs``), and ``python docs/hooks.py --readme`` rewrites the README's key
results table from the same file (and its scale table from :data:`SCALE_CSV`: copy a new
``mrta bench lookahead-scale --csv`` file there). Run as a script it also prints any
marker's Markdown:
``python docs/hooks.py results physics``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
import statistics
import sys
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS_CSV = HERE / "data" / "thesis_grid_runs.csv"
RESULTS_CONFIG = HERE / "data" / "thesis_grid_config.json"
SCALE_CSV = HERE / "data" / "lookahead_scale.csv"
README = ROOT / "README.md"
MARKER = re.compile(r"^<!-- mrta:([a-z-]+)((?: [^ \n]+)*) -->$", re.MULTILINE)
README_BLOCK = re.compile(r"(<!-- results:begin -->\n)(.*?)(<!-- results:end -->)", re.DOTALL)
README_SCALE = re.compile(r"(<!-- scale:begin -->\n)(.*?)(<!-- scale:end -->)", re.DOTALL)

# the thesis's four (the best of them is lookahead's yardstick) and the columns of the tables
THESIS = ("spatial_queue", "greedy", "auction", "hungarian")
COLUMNS = THESIS + ("hungarian_online", "lookahead")


# ----------------------------------------------------------------- helpers
def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    from mrta_env.api.tables import markdown_table

    return markdown_table(header, rows)


def _label(name: str) -> str:
    from baselines.styles import label

    return label(name)


# ----------------------------------------------------------------- code tables
def config(section: str = "EnvConfig") -> str:
    """The keys of the config section ``section`` (a class of :mod:`mrta_env.config`)."""
    import mrta_env.config as cfg
    from mrta_env.api.tables import config_table

    return config_table(getattr(cfg, section))


def _schema(kind: Any) -> str:
    fields = [f"{f.name}: {f.wire}" for f in kind.fields]
    if kind.tail is not None:
        fields.append(f"{kind.tail.name}: {kind.tail.wire}[]")
    return ", ".join(fields) or "(none)"


def system_messages() -> str:
    """The message kinds the robots' own software sends (the distributed mode's radio)."""
    from mrta_env.sim.messages import SYSTEM_KINDS

    return _table(("kind", "payload (wire types)", "bytes with the 4-byte header", "meaning"),
                  ((f"``{k.name}``", _schema(k), k.size(), k.doc)
                   for k in SYSTEM_KINDS.values()))


def allocators() -> str:
    """One row per registered allocator, from its spec."""
    import policies

    rows = []
    for s in policies.specs():
        rows.append((f"``{s.name}``", s.style.label, s.kind, s.summary,
                     s.retire or "-", "yes" if s.distributed else "ideal only",
                     ", ".join(f"``{m.name}``" for m in s.messages) or "-",
                     ", ".join(f"``{v}``" for v in s.variants) or "-",
                     "yes" if s.in_grid else "no"))
    return _table(("name", "label", "kind", "summary", "retire rule", "distributed",
                   "own messages", "variants", "in the default grids"), rows)


def allocator_messages() -> str:
    """Every message kind an allocator declares, with its schema and who sends it."""
    import policies

    senders: dict[str, list[str]] = defaultdict(list)
    kinds: dict[str, Any] = {}
    for s in policies.specs():
        for m in s.messages:
            kinds[m.name] = m
            senders[m.name].append(f"``{s.name}``")
    rows = [(f"``{k.name}``", _schema(k), k.size(), "yes" if k.frees_sender else "no",
             "yes" if k.counts_rebids else "no", k.doc, ", ".join(senders[name]))
            for name, k in sorted(kinds.items())]
    return _table(("kind", "payload (wire types)", "bytes (empty tail)",
                   "frees the sender", "counts re-bids", "meaning", "declared by"), rows)


def allocator_docs() -> str:
    """A section per registered allocator: its label and summary, then the docstring of the
    module of its ideal allocator (the algorithm, its messages, its distributed protocol),
    through mkdocstrings."""
    import policies

    out = []
    for s in policies.specs():
        out += [f"### `{s.name}` ({s.style.label})", "", f"{s.summary}.", "",
                f"::: {s.build.__module__}", "    options:", "      members: false",
                "      show_root_heading: false", ""]
    return "\n".join(out)


def _first_sentence(doc: str) -> str:
    """The docstring's first sentence (up to the first full stop followed by a space, outside
    code spans, or the end of its first paragraph), on one line."""
    para = " ".join(doc.strip().split("\n\n", 1)[0].split())
    out = ""
    for part in re.split(r"(``.*?``|`[^`]*`)", para):
        end = None if part.startswith("`") else re.search(r"(?<![ .][a-z])\.(\s|$)", part)
        if end is not None:
            return out + part[:end.start() + 1]
        out += part
    return out


def modules(*packages: str) -> str:
    """One row per module of ``packages`` (folders of the repository): its path and the
    first sentence of its docstring."""
    import ast

    rows = []
    for package in packages:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
            rows.append((f"``{path.relative_to(ROOT).as_posix()}``", _first_sentence(doc)))
    return _table(("module", "job (its docstring's first sentence)"), rows)


def changelog() -> str:
    """``CHANGELOG.md`` of the repository, its links to ``docs/`` made relative to the site."""
    return (ROOT / "CHANGELOG.md").read_text(encoding="utf-8").replace("](docs/", "](")


def worlds() -> str:
    """The shipped worlds by tier."""
    from mrta_env import worlds as w

    names = w.names()
    rows = []
    for tier in w.TIERS:
        mine = [n for n in names if w.parse_world_name(n + ".csv")[0] == tier]
        rows.append((tier, len(mine), f"``{mine[0]}`` .. ``{mine[-1]}``"))
    return _table(("tasks", "worlds", "names"), rows)


def help_text(*command: str) -> str:
    """``mrta COMMAND --help``, as a fenced block (100 columns)."""
    from baselines.cli import build_parser

    if command[:1] == ("train",):  # its options belong to train.cli's own parser
        from train.cli import build_parser as train_parser

        target = train_parser()
    else:
        parser = build_parser()
        sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        target = sub.choices[command[0]] if command else parser
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        text = target.format_help()
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return "```text\n" + text.rstrip() + "\n```"


# ----------------------------------------------------------------- results
def load_runs(path: Path = RESULTS_CSV) -> list[dict[str, str]]:
    """The rows of a grid's ``runs.csv``."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def load_config(path: Path = RESULTS_CONFIG) -> dict[str, Any]:
    """The grid's ``config.json``."""
    return json.loads(path.read_text(encoding="utf-8"))


def _defaults(row: dict[str, str]) -> bool:
    """A run at the scenario axes' defaults (ideal coordination, a perfect radio, no
    failures): what the thesis tables read."""
    return (row.get("coordination", "ideal") == "ideal" and float(row.get("radio_loss", 0)) == 0
            and float(row.get("radio_latency", 0)) == 0 and int(row.get("failures", 0)) == 0)


def mean_completion(rows: Iterable[dict[str, str]]) -> dict[tuple[str, str, int, int], float]:
    """(motion, allocator, robots, tasks) -> mean completion time (s) over the worlds."""
    times: dict[tuple[str, str, int, int], list[float]] = defaultdict(list)
    for r in rows:
        if _defaults(r) and not r.get("error"):
            times[(r["motion"], r["allocator"], int(r["robots"]), int(r["tasks"]))].append(
                float(r["completion_time"]))
    return {k: statistics.fmean(v) for k, v in times.items()}


def _points(means: dict[tuple[str, str, int, int], float], motion: str) -> list[tuple[int, int]]:
    return sorted({(r, t) for (m, _, r, t) in means if m == motion})


def lookahead_rows(means: dict[tuple[str, str, int, int], float], motion: str
                   ) -> list[tuple[Any, ...]]:
    """Per grid point: each column's mean, the best of the thesis's four, and how far
    lookahead's mean is below it (+: lookahead is faster)."""
    out = []
    for robots, tasks in _points(means, motion):
        vals = {a: means.get((motion, a, robots, tasks)) for a in COLUMNS}
        four = {a: v for a, v in vals.items() if a in THESIS and v is not None}
        best = min(four, key=four.__getitem__) if four else None
        look = vals["lookahead"]
        gain = (f"{100 * (four[best] - look) / four[best]:+.1f}%"
                if best is not None and look is not None else "-")
        out.append((f"{robots} x {tasks}", *(f"{v:.1f}" if v is not None else "-"
                                            for v in vals.values()),
                    f"{_label(best)} {four[best]:.1f}" if best else "-", gain))
    return out


def _gap_cells(path: Path, robots: int, tasks: int) -> tuple[str, str]:
    """Lookahead's mean gap (%) at one kinematic point to section 4's optimum and to the env
    rule's, each over the worlds (to the optimum where proven, "opt", else to the proven
    lower bound, "LB"), by :mod:`baselines.bench.lookahead_targets`."""
    from baselines.bench import lookahead_targets as lt

    per_world = lt.from_runs(path, "kinematic")
    worlds = sorted(w for (a, m, n, w) in per_world
                    if (a, m, n) == ("lookahead", robots, tasks))
    times = [per_world["lookahead", robots, tasks, w] for w in worlds]
    cells = lt.optimum_gaps(times, robots, tasks, lt.optima(lt.OPTIMA),
                            lt.optima(lt.HOLD_OPTIMA))
    return tuple(f"{g:.1f}% ({kind})" if g == g else "-" for g, kind in cells)  # type: ignore


def results(motion: str = "physics", path: Path = RESULTS_CSV) -> str:
    """The thesis grid's mean completion times (s) for ``motion``, with lookahead against
    the best of the thesis's four, and the count of points where it is 10% or more below; in
    the kinematic model also lookahead's gaps to the two optima (:func:`_gap_cells`)."""
    means = mean_completion(load_runs(path))
    rows = lookahead_rows(means, motion)
    header = ["robots x tasks", *(_label(a) for a in COLUMNS), "best of the four",
              "lookahead vs best"]
    if motion == "kinematic":
        header += ["lookahead's gap to section 4", "lookahead's gap to the env rule"]
        rows = [(*row, *_gap_cells(path, *map(int, row[0].split(" x ")))) for row in rows]
    hits = sum(1 for r in rows if r[len(COLUMNS) + 2] != "-"
               and float(r[len(COLUMNS) + 2].rstrip("%")) >= 10)
    return (_table(header, rows) + f"\n\nlookahead >= 10% below the best of the four at "
            f"{hits} of {len(rows)} points ({motion})")


def results_all(path: Path = RESULTS_CSV) -> str:
    """Every allocator of the grid (variants included): mean completion time over all grid
    points and worlds, per motion model, and runs complete."""
    runs = [r for r in load_runs(path) if _defaults(r)]
    motions = sorted({r["motion"] for r in runs}, key=lambda m: (m != "physics", m))
    names = sorted({r["allocator"] for r in runs},
                   key=lambda a: (a not in COLUMNS, COLUMNS.index(a) if a in COLUMNS else 0, a))
    rows = []
    for a in names:
        cells = []
        for m in motions:
            mine = [r for r in runs if r["allocator"] == a and r["motion"] == m]
            done = sum(r["all_tasks_complete"] == "True" for r in mine)
            mean = statistics.fmean(float(r["completion_time"]) for r in mine) if mine else None
            cells += [f"{mean:.1f}" if mean is not None else "-", f"{done} / {len(mine)}"]
        rows.append((f"``{a}``", _label(a), *cells))
    header = ["allocator", "label"]
    for m in motions:
        header += [f"{m}: mean completion (s)", f"{m}: runs complete"]
    return _table(header, rows)


def conditions(path: Path = RESULTS_CSV, config_path: Path = RESULTS_CONFIG) -> str:
    """What the results file holds and which code made it (from the rows and ``config.json``)."""
    runs = load_runs(path)
    cfg = load_config(config_path)
    grid = cfg.get("grid", {})
    errors = sum(1 for r in runs if r.get("error"))
    truncated = sum(1 for r in runs if r.get("truncated") == "True")
    complete = sum(1 for r in runs if r.get("all_tasks_complete") == "True")
    wall = sum(float(r["wall_time"]) for r in runs)
    motions = ", ".join(grid.get("motion", [])) or "physics"
    return (f"{len(runs):,} runs ({len(grid.get('policies', []))} allocators x robots "
            f"{', '.join(map(str, grid.get('robots', [])))} x tasks "
            f"{', '.join(map(str, grid.get('tasks', [])))} x {grid.get('worlds')} worlds x "
            f"motion {motions}; grid seed {grid.get('seed')}), {errors} errors, {truncated} "
            f"truncated, {complete:,} with every task complete; code fingerprint "
            f"``{cfg.get('code_fingerprint')}`` (mrta {cfg.get('mrta_version')}, Python "
            f"{cfg.get('python')}, numpy {cfg.get('numpy')}, pymunk {cfg.get('pymunk')}, "
            f"{cfg.get('platform')}); the runs' own wall time adds up to {wall:,.0f} s.")


def readme_results(path: Path = RESULTS_CSV) -> str:
    """The README's key results table: per motion model, the mean over the 16 grid points of
    each column's mean completion time (s), and lookahead's count of points 10% below the
    best of the four."""
    means = mean_completion(load_runs(path))
    rows = []
    for motion in ("physics", "kinematic"):
        points = _points(means, motion)
        if not points:
            continue
        cells = []
        for a in COLUMNS:
            vals = [means[(motion, a, r, t)] for r, t in points if (motion, a, r, t) in means]
            cells.append(f"{statistics.fmean(vals):.1f}" if vals else "-")
        hits = sum(1 for row in lookahead_rows(means, motion)
                   if row[-1] != "-" and float(row[-1].rstrip("%")) >= 10)
        rows.append((motion, *cells, f"{hits} of {len(points)}"))
    header = ("motion", *(_label(a) for a in COLUMNS), "points with lookahead >= 10% below "
              "the best of TM, DG, RA, H")
    return _table(header, rows)


def scale(path: Path = SCALE_CSV) -> str:
    """The report's scale table and targets from the shipped scale rows
    (:func:`baselines.scale_report.scale_table` and :func:`~baselines.scale_report.
    scale_targets`)."""
    from baselines.scale_report import read_scale, scale_table, scale_targets

    rows = read_scale(path)
    return "\n".join([*scale_table(rows), "", "Issue 32's targets, read from these rows:", "",
                      *scale_targets(rows)])


def readme_scale(path: Path = SCALE_CSV) -> str:
    """The README's scale table: per case, lookahead's mean and largest decision (wall and
    CPU time), greedy's mean, lookahead's longest episode (wall and CPU time) and the three
    allocators' mean completion times (s)."""
    from baselines.scale_report import by_case, read_scale, scale_figures

    out = []
    for case, policies in by_case(read_scale(path)):
        by = {p: scale_figures(v) for p, v in policies.items()}
        look, dg = by.get("lookahead"), by.get("greedy")
        if look is None:
            continue
        size, arena = case.split("@")
        cts = " / ".join(f"{by[p]['ct']:.1f}" if p in by else "-"
                         for p in ("lookahead", "hungarian_online", "greedy"))
        out.append((f"{size.replace('x', ' x ')}, {arena} m", look["worlds"],
                    f"{look['mean'] * 1e3:.0f} / {look['cpu_mean'] * 1e3:.0f} ms",
                    f"{look['max']:.2f} / {look['cpu_max']:.2f} s",
                    f"{dg['mean'] * 1e3:.1f} / {dg['cpu_mean'] * 1e3:.1f} ms" if dg else "-",
                    f"{look['wall_max']:.0f} / {look['episode_cpu_max']:.0f} s", cts))
    header = ("robots x tasks, arena", "worlds", "mean decision (wall / CPU)",
              "max decision (wall / CPU)", "DG's mean decision", "longest episode",
              "completion (s): lookahead / H-online / DG")
    return _table(header, out)


def write_readme(path: Path = README) -> bool:
    """Rewrite the README's blocks between ``<!-- results:begin -->`` and
    ``<!-- results:end -->`` from :data:`RESULTS_CSV` and between ``<!-- scale:begin -->``
    and ``<!-- scale:end -->`` from :data:`SCALE_CSV`; True when it changed."""
    text = path.read_text(encoding="utf-8")
    new = README_BLOCK.sub(lambda m: m.group(1) + readme_results() + "\n" + m.group(3), text)
    new = README_SCALE.sub(lambda m: m.group(1) + readme_scale() + "\n" + m.group(3), new)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


# ----------------------------------------------------------------- the hook
def _code_tables() -> dict[str, Callable[..., str]]:
    from mrta_env.api import tables

    return {"actions": tables.action_table, "observations": tables.observation_table,
            "features": tables.feature_table, "rewards": tables.reward_table}


GENERATORS: dict[str, Callable[..., str]] = {
    "config": config,
    "system-messages": system_messages,
    "allocators": allocators,
    "allocator-messages": allocator_messages,
    "allocator-docs": allocator_docs,
    "worlds": worlds,
    "modules": modules,
    "changelog": changelog,
    "help": help_text,
    "results": results,
    "results-all": results_all,
    "results-conditions": conditions,
    "scale": scale,
}


def generate(name: str, *args: str) -> str:
    """The Markdown of marker ``name`` with ``args``; KeyError names the markers."""
    table = {**_code_tables(), **GENERATORS}
    if name not in table:
        raise KeyError(f"unknown docs marker {name!r}; known: {', '.join(sorted(table))}")
    with contextlib.redirect_stdout(io.StringIO()):  # imports print nothing into a page
        return table[name](*args)


def expand(markdown: str) -> str:
    """``markdown`` with every marker line replaced by its generated Markdown."""
    return MARKER.sub(lambda m: generate(m.group(1), *m.group(2).split()), markdown)


def on_config(config: Any, **kwargs: Any) -> Any:
    """Make the repository importable (an installed mrta or a clone) before any page."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    return config


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """MkDocs: expand the page's markers."""
    return expand(markdown)


ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj):<code>(~?)([^<]*)</code>")
DOC_TABLE = re.compile(r"<p>\{\{(action|observation|feature|reward) table\}\}</p>")


def _doc_table(match: re.Match[str]) -> str:
    """A ``{{NAME table}}`` line of a docstring (the env's: the same tables its ``__doc__``
    gets at import, :mod:`mrta_env.api.tables`) as an HTML table."""
    import markdown

    return markdown.markdown(_code_tables()[match.group(1) + "s"](), extensions=["tables"])


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """MkDocs: in the docstrings that mkdocstrings rendered (it reads the source, not the
    runtime ``__doc__``), the ``{{NAME table}}`` lines as their tables, and the Sphinx roles
    as plain code, as Sphinx shows them (``:class:`a.B``` as ``a.B``, ``:class:`~a.B``` as
    ``B``): the reference pages render docstrings as Markdown, which knows no roles."""
    html = DOC_TABLE.sub(_doc_table, html)
    return ROLE.sub(lambda m: "<code>" + (m.group(2).rsplit(".", 1)[-1] if m.group(1)
                                          else m.group(2)) + "</code>", html)


if __name__ == "__main__":
    on_config(None)
    if sys.argv[1:] == ["--readme"]:
        print("README.md updated" if write_readme() else "README.md already up to date")
    else:
        print(generate(sys.argv[1], *sys.argv[2:]) if len(sys.argv) > 1 else __doc__)
