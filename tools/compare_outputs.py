"""Compare the outputs of two versions of ballast: proof that a refactor changed no behaviour.

Usage::

    python tools/compare_outputs.py BASE [OTHER] [--cache DIR] [--only SUBSTR]

BASE and OTHER are commits of this repository (anything ``git rev-parse`` accepts) or the
word ``WORKTREE``: the files of this checkout as they are on disk, uncommitted changes
included. OTHER defaults to ``WORKTREE``. ``--only SUBSTR`` keeps the runs whose name
contains SUBSTR (e.g. ``--only plan/paper``, ``--only estop``).

How a version runs
------------------
A commit is checked out once as ``git worktree add --detach /tmp/ballast-compare/wt-<sha>``
(reused when it exists) and run as::

    cd <out>/_cwd && env PYTHONPATH=<tree>/src MPLBACKEND=Agg PYTHONHASHSEED=0 \
        OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
        /work/main/.venv/bin/python -m ballast ...

(``WORKTREE``: ``PYTHONPATH=/work/main/src``). The venv has ballast installed editable from
/work/main/src, through a ``.pth`` file, so ``PYTHONPATH`` comes first and the tree's copy
is imported; each version's ``ballast.__file__`` is printed once and the script stops
(exit 2) when it is not ``<tree>/src/ballast/__init__.py``. Runs go two at a time (the
sweep, whose Dask cluster has two workers of its own, runs alone after the others).

The runs, their list taken from BASE:

* ``plan/<NAME>``: ``plan NAME --out DIR --no-figures`` for every built-in scenario that
  ``ballast scenarios`` lists (the sweep ``paper-envelope`` is not among them);
* ``file/<relative path>``: ``plan /tmp/ballast-compare/inputs/<relative path>.toml --out DIR
  --no-figures`` for every scenario file under tests/scenarios/, tests/scenarios_urdf/ and
  benchmarks/others/, and every other ``*.toml`` under tests/ on which BASE's ``plan`` does
  not exit 2 (a sweep spec or another TOML file; such a file is then left out of both). The
  files are copied from BASE's tree once, with the files they name relative to themselves
  (any string value of the TOML that is an existing file beside it: URDF, CSV, MCAP), so
  both versions read the same absolute paths;
* ``estop/paper-estop``: ``estop paper-estop --find-decel --out DIR``;
* ``sweep/paper-envelope``: ``sweep paper-envelope --out DIR``.

A commit's outputs are cached in ``DIR/out-<sha>/`` (``--cache DIR``, default
/tmp/ballast-compare), one folder per run plus ``manifest.json`` (each run's command line,
the hashes of its input files, its exit code, stderr and wall time); a run is repeated only
when its command line or inputs changed. ``WORKTREE`` is always run again, into
/tmp/ballast-compare/out-worktree/ (wiped first).

What is compared
----------------
Every run's exit code (3, infeasible but written, is an ordinary result), and its stderr
as text when the code is neither 0 nor 3. Then every file either version wrote: a file that
only one of them has is a difference. ``*.csv`` (same header and shape; numbers to
``|a - b| <= 1e-12 * max(1, |a|)``, NaN equal to NaN; other cells exactly), ``*.json``
(recursively, numbers the same way, strings, booleans, nulls and key sets exactly; floats
inside strings, such as a span's ``detail``, as strings), and ``*.parquet`` (a file, or a
dataset folder of ``part-*.parquet`` read whole; rows deduplicated and sorted by ``key``,
since the parts' names and order come from the clock; then as CSV). Other files (figures)
are compared by presence only. In every string, the version's tree
(``/tmp/ballast-compare/wt-<sha>`` or ``/work/main``) reads as ``<tree>`` and its output
folder as ``<out>``: the scenario's resolved data files (``scenario_spec.robot.urdf``,
``motion.file``, ``force.file`` of the built-ins) are absolute paths into the tree.

Wall times are not compared: a JSON key or a CSV/parquet column is ignored, with all below
it, when its name contains ``seconds``, ``wall``, ``elapsed`` or ``time_s``, or is
``planned_at``, ``created`` or ``version``. In the outputs of 4b404a0 these are exactly
``seconds`` (summary.json: the planning time; results.parquet's column: each plan's time)
and ``stage_seconds`` (summary.json: each stage's time); estop.json and sweep.json have
none. Each comparison lists the ignored keys that it met.

Output: one line per output, ``unchanged  <name>/<file>`` or ``CHANGED    <name>/<file>:
<first difference>`` (the path into the JSON, or the column and row, with the largest
absolute difference of the file), then ``N outputs compared, K changed``. Exit status 0
iff K == 0; 2 when a version cannot be run at all. Progress goes to stderr.

``--compare-dirs A B`` compares two output folders (``out-<sha>`` or copies of them)
directly, without running anything: handy to check that a perturbed copy is flagged.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
PYTHON = REPO / ".venv" / "bin" / "python"
WORK = Path("/tmp/ballast-compare")
INPUTS = WORK / "inputs"
WORKTREE = "WORKTREE"
MANIFEST = "manifest.json"
FORMAT = 1  # of manifest.json; another number invalidates every cached run
RTOL = 1e-12
JOB_TIMEOUT = 3600.0  # [s] a run that takes longer is recorded as exit -1
SCENARIO_DIRS = ("tests/scenarios", "tests/scenarios_urdf", "benchmarks/others")
ESTOP = ("paper-estop", ["--find-decel"])
SWEEP = "paper-envelope"
TIME_KEY_PARTS = ("seconds", "wall", "elapsed", "time_s")
TIME_KEYS = frozenset({"stage_seconds", "planned_at", "created", "version"})
NOT_COMPARED = ("manifest.json", "_logs", "_cwd")


def is_time_key(key: str) -> bool:
    """A JSON key or a table's column that holds a wall time (not compared)."""
    k = key.lower()
    return k in TIME_KEYS or any(part in k for part in TIME_KEY_PARTS)


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(REPO), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


# ----------------------------------------------------------------------------------------
# versions and runs


@dataclass
class Version:
    label: str  # the commit as given, or WORKTREE
    sha: str | None  # None: the work tree
    tree: Path
    out: Path
    cached: bool
    manifest: dict = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def roots(self) -> list[tuple[str, str]]:
        """What each string's absolute paths into this version read as."""
        return [(str(self.out), "<out>"), (str(self.tree), "<tree>")]

    def env(self) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items()
               if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")}
        env.update(PYTHONPATH=str(self.tree / "src"), MPLBACKEND="Agg", PYTHONHASHSEED="0",
                   OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
                   COLUMNS="200")
        return env

    def save_manifest(self) -> None:
        with self.lock:
            tmp = self.out / f".{MANIFEST}.tmp"
            tmp.write_text(json.dumps(self.manifest, indent=1) + "\n")
            os.replace(tmp, self.out / MANIFEST)


def resolve(spec: str, cache: Path) -> Version:
    if spec == WORKTREE:
        return Version(WORKTREE, None, REPO, WORK / "out-worktree", cached=False)
    try:
        sha = git("rev-parse", "--verify", "--end-of-options", f"{spec}^{{commit}}")
    except subprocess.CalledProcessError as exc:
        raise SystemExit(f"compare_outputs: {spec!r} is not a commit: {exc.stderr.strip()}") \
            from None
    return Version(spec, sha, WORK / f"wt-{sha}", cache / f"out-{sha}", cached=True)


def ensure_tree(v: Version) -> None:
    """The commit's files in a detached worktree, made once."""
    if v.sha is None:
        return
    if v.tree.is_dir():
        try:
            head = subprocess.run(["git", "-C", str(v.tree), "rev-parse", "HEAD"], check=True,
                                  capture_output=True, text=True).stdout.strip()
        except subprocess.CalledProcessError:
            head = ""
        if head != v.sha:
            raise SystemExit(f"compare_outputs: {v.tree} exists but is not a worktree at "
                             f"{v.sha}; remove it (git worktree remove --force {v.tree})")
        return
    git("worktree", "prune")
    log(f"git worktree add --detach {v.tree} {v.sha}")
    git("worktree", "add", "--detach", str(v.tree), v.sha)


def probe(v: Version) -> None:
    """Fail loudly unless this version's ``import ballast`` is its own tree's."""
    expected = (v.tree / "src" / "ballast" / "__init__.py").resolve()
    run = subprocess.run([str(PYTHON), "-c", "import ballast; print(ballast.__file__)"],
                         env=v.env(), cwd=v.out / "_cwd", capture_output=True, text=True)
    got = run.stdout.strip()
    log(f"{v.label}: ballast.__file__ = {got or run.stderr.strip()}")
    if run.returncode != 0 or Path(got).resolve() != expected:
        raise SystemExit(f"compare_outputs: {v.label} imports ballast from {got or '(nothing)'}"
                         f", not {expected}:\n{run.stderr}")
    v.manifest["ballast_file"] = got


def prepare(v: Version) -> None:
    """The version's tree and output folder, its manifest (cached runs) and its probe."""
    ensure_tree(v)
    if not v.cached and v.out.exists():
        shutil.rmtree(v.out)
    (v.out / "_cwd").mkdir(parents=True, exist_ok=True)
    (v.out / "_logs").mkdir(exist_ok=True)
    old = {}
    if v.cached and (v.out / MANIFEST).is_file():
        old = json.loads((v.out / MANIFEST).read_text())
        if old.get("format") != FORMAT or old.get("sha") != v.sha:
            old = {}
    v.manifest = {"format": FORMAT, "label": v.label, "sha": v.sha, "tree": str(v.tree),
                  "out": str(v.out), "runs": old.get("runs", {})}
    probe(v)
    v.save_manifest()


@dataclass
class Job:
    name: str  # also the folder of its outputs
    args: list[str]  # after `python -m ballast`, the output folder as {out}
    inputs: list[Path] = field(default_factory=list)  # files outside the tree it reads
    exclusive: bool = False  # runs alone (it has worker processes of its own)
    probe: bool = False  # dropped when BASE's plan exits 2 (not a scenario file)

    def argv(self, v: Version) -> list[str]:
        out = str(v.out / self.name)
        return [str(PYTHON), "-m", "ballast", *(out if a == "{out}" else a for a in self.args)]

    def spec(self, v: Version) -> dict:
        return {"argv": self.argv(v), "inputs": {str(p): sha256(p) for p in self.inputs}}


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_job(v: Version, job: Job) -> None:
    spec = job.spec(v)
    old = v.manifest["runs"].get(job.name)
    if v.cached and old is not None and {k: old.get(k) for k in spec} == spec \
            and (v.out / job.name).exists():
        return
    out = v.out / job.name
    if out.exists():
        shutil.rmtree(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    argv = spec["argv"]
    log(f"{v.label}: run  cd {v.out / '_cwd'} && PYTHONPATH={v.tree / 'src'} MPLBACKEND=Agg "
        f"{' '.join(argv)}")
    started = time.perf_counter()
    try:
        done = subprocess.run(argv, env=v.env(), cwd=v.out / "_cwd", capture_output=True,
                              text=True, timeout=JOB_TIMEOUT)
        rc, stdout, stderr = done.returncode, done.stdout, done.stderr
    except subprocess.TimeoutExpired as exc:
        rc, stdout, stderr = -1, str(exc.stdout or ""), f"timeout after {JOB_TIMEOUT:g} s"
    seconds = time.perf_counter() - started
    logs = v.out / "_logs" / job.name
    logs.parent.mkdir(parents=True, exist_ok=True)
    logs.with_name(logs.name + ".stdout").write_text(stdout)
    logs.with_name(logs.name + ".stderr").write_text(stderr)
    log(f"{v.label}: done {job.name}: exit {rc} in {seconds:.1f} s")
    with v.lock:
        v.manifest["runs"][job.name] = {**spec, "rc": rc, "stderr": stderr,
                                        "seconds": round(seconds, 3)}
    v.save_manifest()


def run_all(v: Version, jobs: list[Job]) -> float:
    """Run (or take from the cache) every job; returns the wall time [s]."""
    started = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        for f in [pool.submit(run_job, v, j) for j in jobs if not j.exclusive]:
            f.result()
    for j in jobs:
        if j.exclusive:
            run_job(v, j)
    return time.perf_counter() - started


def builtin_names(v: Version) -> list[str]:
    done = subprocess.run([str(PYTHON), "-m", "ballast", "scenarios"], env=v.env(),
                          cwd=v.out / "_cwd", capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"compare_outputs: {v.label}: `ballast scenarios` failed:\n{done.stderr}")
    return [line.split()[0] for line in done.stdout.splitlines() if line[:1].strip()]


def referenced_files(toml: Path, tree: Path) -> list[Path]:
    """Files a scenario file names relative to itself (any string value that is one)."""
    try:
        data = tomllib.loads(toml.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return []
    found: list[Path] = []

    def walk(x) -> None:
        if isinstance(x, dict):
            for value in x.values():
                walk(value)
        elif isinstance(x, list):
            for value in x:
                walk(value)
        elif isinstance(x, str) and x and "://" not in x and not os.path.isabs(x) \
                and "\n" not in x:
            p = (toml.parent / x).resolve()
            if p.is_file() and p.is_relative_to(tree.resolve()):
                found.append(p)

    walk(data)
    return found


def scenario_files(base: Version) -> list[tuple[Path, bool]]:
    """BASE's scenario files (relative to its tree) and whether each needs BASE's plan to
    tell it from a sweep spec."""
    tree = base.tree
    named = sorted({p.relative_to(tree) for d in SCENARIO_DIRS for p in (tree / d).rglob("*.toml")})
    others = sorted(p.relative_to(tree) for p in (tree / "tests").rglob("*.toml")
                    if p.relative_to(tree) not in named and "__pycache__" not in p.parts)
    return [(p, False) for p in named] + [(p, True) for p in others]


def copy_input(base: Version, rel: Path) -> list[Path]:
    """Copy a file of BASE's tree (and what it names) into INPUTS; returns the copies."""
    tree = base.tree.resolve()
    sources = [tree / rel, *referenced_files(tree / rel, tree)]
    copies = []
    for src in sources:
        dst = INPUTS / src.relative_to(tree)
        dst.parent.mkdir(parents=True, exist_ok=True)
        if not dst.is_file() or dst.read_bytes() != src.read_bytes():
            shutil.copyfile(src, dst)
        copies.append(dst)
    return copies


def make_jobs(base: Version) -> list[Job]:
    jobs = [Job(f"estop/{ESTOP[0]}", ["estop", ESTOP[0], *ESTOP[1], "--out", "{out}"])]
    jobs += [Job(f"plan/{name}", ["plan", name, "--out", "{out}", "--no-figures"])
             for name in builtin_names(base)]
    for rel, needs_probe in scenario_files(base):
        copies = copy_input(base, rel)
        jobs.append(Job(f"file/{rel.with_suffix('').as_posix()}",
                        ["plan", str(copies[0]), "--out", "{out}", "--no-figures"],
                        inputs=copies, probe=needs_probe))
    jobs.append(Job(f"sweep/{SWEEP}", ["sweep", SWEEP, "--out", "{out}"], exclusive=True))
    return jobs


# ----------------------------------------------------------------------------------------
# comparison


@dataclass
class Diff:
    """The differences found in one output: the first one described, and the largest
    absolute difference between numbers."""
    first: str | None = None
    count: int = 0
    max_abs: float | None = None  # None: no two numbers differ
    ignored: set = field(default_factory=set)

    def add(self, where: str, what: str, abs_diff: float | None = None) -> None:
        self.count += 1
        if self.first is None:
            self.first = f"{where}: {what}"
        self.number(abs_diff)

    def number(self, abs_diff: float | None) -> None:
        if abs_diff is not None and not math.isnan(abs_diff):
            self.max_abs = abs_diff if self.max_abs is None else max(self.max_abs, abs_diff)

    def text(self) -> str:
        more = f" (+{self.count - 1} more differences)" if self.count > 1 else ""
        top = "" if self.max_abs is None else f"; max abs diff {self.max_abs:.3g}"
        return f"{self.first}{more}{top}"


def normalise(s: str, roots: list[tuple[str, str]]) -> str:
    for root, name in roots:
        s = s.replace(root, name)
    return s


def as_number(x) -> float | None:
    if isinstance(x, bool) or x is None:
        return None
    if isinstance(x, int | float | np.integer | np.floating):
        return float(x)
    try:
        return float(x)
    except (TypeError, ValueError):
        return None


def numbers_equal(a: float, b: float) -> bool:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return True
    return abs(a - b) <= RTOL * max(1.0, abs(a))


def short(x) -> str:
    text = repr(x)
    return text if len(text) <= 80 else text[:77] + "..."


def compare_json(a, b, path: str, diff: Diff, ra, rb) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            where = f"{path}.{key}"
            if is_time_key(str(key)):
                diff.ignored.add(str(key))
            elif key not in b:
                diff.add(where, "only in BASE")
            elif key not in a:
                diff.add(where, "only in OTHER")
            else:
                compare_json(a[key], b[key], where, diff, ra, rb)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            diff.add(path, f"length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            compare_json(x, y, f"{path}[{i}]", diff, ra, rb)
    elif isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        if not (type(a) is type(b) and a == b):
            diff.add(path, f"{short(a)} vs {short(b)}")
    elif isinstance(a, int | float) and isinstance(b, int | float):
        if type(a) is not type(b):
            diff.add(path, f"{short(a)} vs {short(b)} (type {type(a).__name__} vs "
                           f"{type(b).__name__})", abs(a - b))
        elif not numbers_equal(float(a), float(b)):
            diff.add(path, f"{a!r} vs {b!r} (abs diff {abs(a - b):.3g})", abs(a - b))
    elif isinstance(a, str) and isinstance(b, str):
        if normalise(a, ra) != normalise(b, rb):
            diff.add(path, f"{short(normalise(a, ra))} vs {short(normalise(b, rb))}")
    else:
        diff.add(path, f"{short(a)} vs {short(b)} (type {type(a).__name__} vs "
                       f"{type(b).__name__})")


def compare_tables(ha: list[str], ca: np.ndarray, hb: list[str], cb: np.ndarray, diff: Diff,
                   ra, rb, row_name=lambda i: f"row {i} (line {i + 2})") -> None:
    """Two tables: headers and object arrays of cells (strings, or numbers from parquet);
    ``row_name(i)`` says where row i is."""
    if ha != hb:
        extra = [c for c in ha if c not in hb], [c for c in hb if c not in ha]
        diff.add("header", f"{len(ha)} vs {len(hb)} columns; only in BASE {extra[0]}, only in "
                           f"OTHER {extra[1]}" if extra != ([], []) else "columns reordered")
        return
    if ca.shape != cb.shape:
        diff.add("shape", f"{ca.shape[0]} vs {cb.shape[0]} rows")
        return
    first: tuple[int, int, str, float | None] | None = None
    for j, column in enumerate(ha):
        if is_time_key(column):
            diff.ignored.add(column)
            continue
        for i in np.flatnonzero(ca[:, j] != cb[:, j]):
            x, y = ca[i, j], cb[i, j]
            fx, fy = as_number(x), as_number(y)
            if fx is not None and fy is not None:
                if numbers_equal(fx, fy):
                    continue
                d = abs(fx - fy)
                what = f"{x!r} vs {y!r} (abs diff {d:.3g})"
            else:
                x, y = normalise(str(x), ra), normalise(str(y), rb)
                if x == y:
                    continue
                d, what = None, f"{short(x)} vs {short(y)}"
            diff.count += 1
            diff.number(d)
            if first is None or (i, j) < first[:2]:
                first = (int(i), j, what, d)
    if first is not None:
        i, j, what, _ = first
        diff.first = f"column {ha[j]}, {row_name(i)}: {what}"


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        return [], np.empty((0, 0), dtype=object)
    header, body = rows[0], rows[1:]
    if any(len(r) != len(header) for r in body):  # ragged: pad, so that it compares as text
        body = [r + [""] * (len(header) - len(r)) if len(r) < len(header) else r for r in body]
        width = max(len(r) for r in body)
        header = header + [f"<extra {k}>" for k in range(len(header), width)]
        body = [r + [""] * (width - len(r)) for r in body]
    cells = np.empty((len(body), len(header)), dtype=object)
    for i, r in enumerate(body):
        cells[i, :] = r
    return header, cells


def read_parquet(path: Path) -> tuple[list[str], np.ndarray]:
    import pandas as pd

    if path.is_dir():
        parts = sorted(path.glob("*.parquet"))
        frame = pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True) if parts \
            else pd.DataFrame()
    else:
        frame = pd.read_parquet(path)
    if "key" in frame.columns:  # a sweep's dataset: one row per combination, in no order
        frame = frame.drop_duplicates("key", keep="first").sort_values("key", kind="stable")
    cells = np.empty(frame.shape, dtype=object)
    for j, column in enumerate(frame.columns):
        values = frame[column].to_numpy()
        cells[:, j] = [None if v is None else v.item() if isinstance(v, np.generic) else v
                       for v in values]
    return [str(c) for c in frame.columns], cells


def compare_file(kind: str, pa: Path, pb: Path, ra, rb) -> Diff:
    diff = Diff()
    try:
        if kind == ".json":
            compare_json(json.loads(pa.read_text()), json.loads(pb.read_text()), "$", diff, ra, rb)
        elif kind == ".csv":
            compare_tables(*read_csv(pa), *read_csv(pb), diff, ra, rb)
        elif kind == ".parquet":
            (ha, ca), (hb, cb) = read_parquet(pa), read_parquet(pb)
            k = ha.index("key") if "key" in ha else None

            def row_name(i: int) -> str:
                return f"row {i}" if k is None else f"row {i} (sorted by key; key {ca[i, k]!r})"

            compare_tables(ha, ca, hb, cb, diff, ra, rb, row_name)
    except Exception as exc:  # an unreadable output is a difference, not a crash
        diff.add("read", f"{type(exc).__name__}: {exc}")
    return diff


def outputs(folder: Path) -> dict[str, Path]:
    """Relative name → path of every output under a folder; a parquet dataset folder is
    one output."""
    found: dict[str, Path] = {}
    if not folder.is_dir():
        return found
    for dirpath, dirnames, filenames in os.walk(folder):
        here = Path(dirpath)
        if here == folder:
            dirnames[:] = [d for d in dirnames if d not in NOT_COMPARED]
            filenames = [f for f in filenames if f not in NOT_COMPARED]
        for d in list(dirnames):
            if d.endswith(".parquet"):
                dirnames.remove(d)
                found[(here / d).relative_to(folder).as_posix()] = here / d
        for f in filenames:
            if not f.startswith("."):
                found[(here / f).relative_to(folder).as_posix()] = here / f
    return found


class Report:
    def __init__(self) -> None:
        self.compared = 0
        self.changed = 0
        self.ignored: set[str] = set()

    def line(self, name: str, problem: str | None, note: str = "") -> None:
        self.compared += 1
        if problem is None:
            print(f"unchanged  {name}{note}", flush=True)
        else:
            self.changed += 1
            print(f"CHANGED    {name}: {problem}", flush=True)

    def folder(self, prefix: str, a: Path, b: Path, ra, rb) -> None:
        fa, fb = outputs(a), outputs(b)
        for rel in sorted(set(fa) | set(fb)):
            name = f"{prefix}{rel}"
            if rel not in fb:
                self.line(name, "only in BASE")
            elif rel not in fa:
                self.line(name, "only in OTHER")
            else:
                kind = Path(rel).suffix
                if kind not in (".json", ".csv", ".parquet"):
                    self.line(name, None, "  (present in both; contents not compared)")
                    continue
                diff = compare_file(kind, fa[rel], fb[rel], ra, rb)
                self.ignored |= diff.ignored
                self.line(name, None if diff.count == 0 else diff.text())

    def exit_codes(self, name: str, a: dict | None, b: dict | None, ra, rb) -> None:
        if a is None or b is None:
            self.line(f"{name}/[exit]", f"run only in {'BASE' if b is None else 'OTHER'}")
            return
        if a["rc"] != b["rc"]:
            stderr = (f"; stderr {short(a['stderr'][-300:])} vs {short(b['stderr'][-300:])}"
                      if a["rc"] not in (0, 3) or b["rc"] not in (0, 3) else "")
            self.line(f"{name}/[exit]", f"exit {a['rc']} vs {b['rc']}{stderr}")
        elif a["rc"] not in (0, 3) and normalise(a["stderr"], ra) != normalise(b["stderr"], rb):
            self.line(f"{name}/[exit]", f"exit {a['rc']} in both, stderr differs: "
                                        f"{short(a['stderr'][-300:])} vs {short(b['stderr'][-300:])}")
        else:
            self.line(f"{name}/[exit]", None, f"  ({a['rc']})")

    def close(self) -> int:
        if self.ignored:
            print(f"ignored (wall times): {', '.join(sorted(self.ignored))}")
        print(f"{self.compared} outputs compared, {self.changed} changed")
        return 0 if self.changed == 0 else 1


def roots_of(folder: Path) -> tuple[list[tuple[str, str]], dict]:
    path = folder / MANIFEST
    if not path.is_file():
        return [(str(folder), "<out>")], {}
    m = json.loads(path.read_text())
    return [(m["out"], "<out>"), (m["tree"], "<tree>")], m.get("runs", {})


def compare_dirs(a: Path, b: Path) -> int:
    (ra, runs_a), (rb, runs_b) = roots_of(a), roots_of(b)
    ra = [(str(a), "<out>"), *ra]
    rb = [(str(b), "<out>"), *rb]
    report = Report()
    for name in sorted(set(runs_a) | set(runs_b)):
        report.exit_codes(name, runs_a.get(name), runs_b.get(name), ra, rb)
    report.folder("", a, b, ra, rb)
    return report.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("base", nargs="?", help="a commit, or WORKTREE")
    parser.add_argument("other", nargs="?", default=WORKTREE,
                        help="a commit, or WORKTREE (the default)")
    parser.add_argument("--cache", type=Path, default=WORK,
                        help=f"where a commit's outputs are kept, as out-<sha>/ [{WORK}]")
    parser.add_argument("--only", default=None, help="only the runs whose name contains this")
    parser.add_argument("--compare-dirs", nargs=2, type=Path, metavar=("A", "B"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.compare_dirs:
        return compare_dirs(*(p.resolve() for p in args.compare_dirs))
    if args.base is None:
        parser.error("BASE is required")
    if not PYTHON.is_file():
        raise SystemExit(f"compare_outputs: no {PYTHON}; run `make .venv/.installed` first")
    WORK.mkdir(parents=True, exist_ok=True)
    base, other = resolve(args.base, args.cache.resolve()), resolve(args.other,
                                                                   args.cache.resolve())
    if base.out == other.out:  # the same commit twice (or WORKTREE twice): run it once
        other = base
    prepare(base)
    if other is not base:
        prepare(other)
    jobs = make_jobs(base)
    if args.only:
        jobs = [j for j in jobs if args.only in j.name]
    timings = {}
    for v in (base,) if other is base else (base, other):
        log(f"{v.label} ({v.sha or v.tree}): {len(jobs)} runs into {v.out}")
        timings[v.label] = run_all(v, jobs)
        log(f"{v.label}: {timings[v.label]:.1f} s")
        if v is base:  # a TOML file that BASE's plan refuses is no scenario: left out
            dropped = [j for j in jobs if j.probe and base.manifest["runs"][j.name]["rc"] == 2]
            for j in dropped:
                log(f"not a scenario file (BASE's plan exits 2), left out: {j.args[1]}")
            jobs = [j for j in jobs if j not in dropped]
    report = Report()
    for job in jobs:
        ra_, rb_ = base.manifest["runs"].get(job.name), other.manifest["runs"].get(job.name)
        report.exit_codes(job.name, ra_, rb_, base.roots, other.roots)
        report.folder(f"{job.name}/", base.out / job.name, other.out / job.name, base.roots,
                      other.roots)
    return report.close()


if __name__ == "__main__":
    sys.exit(main())
