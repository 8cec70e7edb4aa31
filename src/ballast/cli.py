"""The ``ballast`` command line: a thin layer over the library.

Exit status: 0 success; 2 bad input (scenario, options, output path); 3 the plan
was written but is infeasible (its spans are listed); 1 an unexpected error.
Errors are one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import sys
from functools import partial
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .exceptions import BallastError, LeavesGroundError, MissingExtraError, OutputError, ScenarioError
from .output.labels import format_pair, format_time, format_value, label
from .output.progress import bar

__all__ = ["app", "main", "run"]

EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Plan a mobile manipulator's arm motion so that it does not tip over.")
console = Console()
err_console = Console(stderr=True)

def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        console.print(f"ballast {version('ballast')}", highlight=False)
        raise typer.Exit()


@app.callback()
def _options(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True,
        help="Print ballast's version and exit.")] = False) -> None:
    """Plan a mobile manipulator's arm motion so that it does not tip over."""


ScenarioArg = Annotated[str, typer.Argument(
    help="Built-in scenario name (see `ballast scenarios`) or path to a TOML file.")]
OutOpt = Annotated[Path | None, typer.Option("--out", "-o",
                   help="Output directory [default: runs/<scenario name>].")]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Show tracebacks.")]


def _fail(exc: BaseException, debug: bool) -> None:
    if debug:
        raise exc
    code = EXIT_BAD_INPUT if isinstance(exc, ScenarioError | OutputError | MissingExtraError) \
        else EXIT_INFEASIBLE if isinstance(exc, LeavesGroundError) else 1
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _summary_table(summary: dict, out: Path) -> Table:
    """The plan's summary: names, units and digits from :mod:`ballast.output.labels` (the report's)."""
    table = Table(title=f"ballast plan: {summary['scenario']}", show_header=False)
    table.add_column(style="bold")
    table.add_column()

    def one(key: str) -> tuple[str, str]:
        return label(key), format_value(key, summary.get(key))

    ok = "[green]yes[/]" if summary["feasible"] else "[red]NO[/]"
    rows = [
        (label("samples"), f"{summary['samples']} at {format_value('dt', summary['dt'])}"),
        (label("zmp_free_peak_x"), one("zmp_free_peak_x")[1] + " at "
         + one("zmp_free_peak_time")[1]),
        format_pair(summary, "min_degree_free", "min_degree"),
        one("zmp_max_abs_x"), one("zmp_max_abs_y"),
        (label("iterations"), f"{summary['iterations']}, residual "
                              f"{format_value('residual', summary['residual'])} (tolerance "
                              f"{format_value('tolerance', summary['tolerance'])})"),
    ]
    if summary.get("level") == 3:  # a world task: the rigid carry is the un-corrected motion
        rigid = summary["min_degree_rigid"]
        l3 = summary["level3"]
        rows = rows[:2] + [
            (label("min_degree").removesuffix(", compensated"),
             ("no rigid carry (the task's height differs)"
              if rigid is None else f"{format_value('min_degree_rigid', rigid)} rigid carry")
             + f" → {format_value('min_degree', summary['min_degree'])} derived ({l3['chosen']})"),
            ("reach offset δ", f"{l3['reach_offset_min'] * 1e3:+.0f} … "
                               f"{l3['reach_offset_max'] * 1e3:+.0f} mm (the arm can "
                               f"{l3['reach_limits'][0] * 1e3:+.0f} … "
                               f"{l3['reach_limits'][1] * 1e3:+.0f} mm)"),
            one("task_error"),
        ] + rows[3:5]
    if "max_required_friction" in summary:  # SPEC §14
        mu = summary.get("friction")
        rows += [(label("max_required_friction"),
                  format_value("max_required_friction", summary["max_required_friction"])
                  + ("" if mu is None else f" (μ = {mu:g})")),
                 format_pair(summary, "min_wheel_load_free", "min_wheel_load")]
    collision = summary.get("collision")
    if collision is not None and collision.get("checked_pairs"):  # SPEC §19
        rows.append(("closest bodies", f"{collision['closest_pair']}: "
                                       f"{collision['min_distance'] * 1e3:.1f} mm at "
                                       f"{collision['min_distance_time']:.3f} s (margin "
                                       f"{collision['margin'] * 1e3:g} mm, "
                                       f"{collision['checked_pairs']} pairs checked)"))
    rows += [
        (label("feasible"), ok),
        one("seconds"),
        ("written to", str(out)),
    ]
    for k, v in rows:
        table.add_row(k, v)
    return table


def _drive_table(summary: dict) -> Table:
    table = Table(title="level 3: the fastest drive (motion time, rest excluded)")
    for col in ("drive", "duration [s]", "÷ frozen-arm optimum"):
        table.add_column(col)
    best = summary["duration_frozen_toppra"]
    for name, key in (("the limits' own profile", "duration_limits"),
                       ("fastest, ballast arm", "duration"),
                       ("fastest, arm frozen", "duration_frozen"),
                       ("time-optimal, arm frozen (toppra, jerk unlimited)",
                        "duration_frozen_toppra")):
        table.add_row(name, f"{summary[key]:.3f}", f"{summary[key] / best:.3f}")
    f = summary["fastest"]
    table.caption = (f"{f['plans']} plans in {f['outer_iterations']} rounds; limits "
                     + ", ".join(f"{k} {v:.3g} m/s²" for k, v in f["limits"].items()))
    return table


SPANS_SHOWN = 10  # rows of the terminal's span table; summary.json keeps every span
FIGURE_PROCESSES = 2  # the figures are drawn in two processes, half each (output.plots)


def _spans_table(spans: list[dict], dt: float) -> Table:
    table = Table(title="where the plan falls short")
    for col in ("reason", "from [s]", "to [s]", "detail"):
        table.add_column(col)
    for s in spans[:SPANS_SHOWN]:
        table.add_row(s["reason"], format_time(s["t_start"], dt), format_time(s["t_end"], dt),
                      s["detail"])
    if len(spans) > SPANS_SHOWN:
        table.caption = (f"and {len(spans) - SPANS_SHOWN} more span"
                         f"{'s' if len(spans) - SPANS_SHOWN > 1 else ''} in summary.json")
    return table


def _plan_and_write(scenario: str, out: Path | None, figures: bool):
    """Load, plan and write a scenario; returns the plan and its directory."""
    from .levels import plan
    from .output.io import check_replaceable, write_plan
    from .validation import load_scenario

    sc = load_scenario(scenario)
    out_dir = out if out is not None else Path("runs") / sc.name
    check_replaceable(out_dir)  # before planning: a folder of the user's own files is refused
    with bar("the fastest drive: drives tried", err_console) as progress:
        result = plan(sc, progress=progress)
    write_plan(result, out_dir, figures=figures, figure_processes=FIGURE_PROCESSES)
    return result, out_dir


@app.command("plan")
def plan_command(scenario: ScenarioArg = "paper", out: OutOpt = None,
                 figures: Annotated[bool, typer.Option(help="Write the figures.")] = True,
                 report: Annotated[bool, typer.Option(
                     "--report", help="Also write report.html (extra 'report').")] = False,
                 debug: DebugOpt = False) -> None:
    """Plan a scenario and write plan.csv, summary.json and figures/."""
    try:
        result, out_dir = _plan_and_write(scenario, out, figures)
        if report:
            from .report import write_report

            write_report(out_dir)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    summary = result.summary()
    console.print(_summary_table(summary, out_dir))
    if result.drive is not None:
        console.print(_drive_table(summary))
    if not result.feasible:
        console.print(_spans_table(summary["spans"], summary["dt"]))
        raise typer.Exit(EXIT_INFEASIBLE)


@app.command("verify")
def verify_command(
    scenario: ScenarioArg = "paper",
    out: OutOpt = None,
    push: Annotated[bool, typer.Option(
        "--push", help="Apply the scenario's tolerated disturbance as a half-sine force pulse "
                       "where the compensated plan is least stable.")] = False,
    push_accel: Annotated[float | None, typer.Option(
        "--push-accel", min=0.0, help="Peak of the push [m/s²] (implies --push); default: "
                                      "the tolerated disturbance.")] = None,
    estop: Annotated[float | None, typer.Option(
        "--estop", help="Replay the emergency stop triggered at this time [s] with the frozen "
                        "and the reactive arm instead (docs: guide/estop; [estop] parameters).")] = None,
    debug: DebugOpt = False,
) -> None:
    """Replay a plan in MuJoCo, frozen arm and compensated, and measure the CoP.

    SCENARIO is a scenario (it is planned first, and the plan written too) or a plan
    directory written by `ballast plan`.
    """
    from dataclasses import replace

    labels = ("frozen arm", "compensated")
    try:
        from .sim import verify
        from .sim.verify import MotionRecord, default_push

        source = Path(scenario)
        if estop is not None:
            record, out_dir = _estop_record(scenario, estop, out)
            labels = ("frozen arm", "reactive arm")
        elif source.is_dir():
            record = MotionRecord.from_directory(source)
            out_dir = out if out is not None else source
        else:
            result, out_dir = _plan_and_write(scenario, out, figures=True)
            record = MotionRecord.from_plan(result)
        the_push: bool | object = push or push_accel is not None
        if the_push and push_accel is not None:
            from .model import build_model
            from .stability.build import build_regions

            robot = build_model(record.scenario)
            base = default_push(record, build_regions(record.scenario, robot), robot)
            the_push = replace(base, accel=push_accel)
        with bar("MuJoCo replays: samples", err_console) as progress:
            ver = verify(record, push=the_push, progress=progress)
        ver.write(out_dir)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    console.print(_verify_table(ver.summary(), out_dir, labels))
    if not ver.proven:
        raise typer.Exit(EXIT_INFEASIBLE)


def _estop_record(scenario: str, t_trigger: float, out: Path | None):
    """The stop at ``t_trigger``: its frozen and reactive responses planned and written
    (``DIR/frozen/``, ``DIR/reactive/``), and the record MuJoCo replays (the reactive arm as
    the compensated motion, the frozen arm as the un-corrected one)."""
    import numpy as np

    from .estop.analysis import analyse, response_plan, write_estop
    from .estop.responses import EStop
    from .levels import plan
    from .sim.verify import MotionRecord
    from .validation import load_scenario

    sc = load_scenario(scenario)
    values = _estop_parameters(sc, None, None, None, None, t_trigger)
    drive = plan(sc)
    start, end = sc.solver.rest, sc.solver.rest + drive.motion_time
    if not start < t_trigger < end:
        raise ScenarioError(f"{sc.name}: --estop: {t_trigger:g} s is outside the moving part of "
                            f"the drive, ({start:.3f}, {end:.3f}) s")
    stop = EStop(values["decel"], values["jerk"], values["latency"])
    analysis = analyse(drive, stop, [t_trigger], responses=("frozen", "reactive"))
    out_dir = out if out is not None else Path("runs") / sc.name / f"estop-{t_trigger:g}"
    write_estop(analysis, drive, out_dir, at=analysis.worst)
    frozen, reactive = analysis.worst["frozen"], analysis.worst["reactive"]
    fp = response_plan(frozen, drive, frozen, stop)
    rp = response_plan(reactive, drive, frozen, stop)
    record = MotionRecord(sc, rp.t, np.column_stack([rp.position, rp.yaw]), rp.q, fp.zmp,
                          rp.zmp, None, np.column_stack([fp.position, fp.yaw]), fp.q)
    return record, out_dir


def _verify_table(summary: dict, out: Path,
                  labels: tuple[str, str] = ("frozen arm", "compensated")) -> Table:
    table = Table(title=f"ballast verify: {summary['scenario']} (MuJoCo)")
    table.add_column("")
    table.add_column(labels[0])
    table.add_column(labels[1])

    def cell(key: str, value) -> str:  # a yes is bad news here (lift-off, tipped): red
        text = format_value(key, value)
        return text if not isinstance(value, bool) else f"[{'red' if value else 'green'}]{text}[/]"

    for key in ("cop_rms", "cop_max", "min_wheel_load", "lift_off", "lift_off_time", "tipped",
                "max_tilt"):
        table.add_row(label(key).removesuffix(", compensated"),
                      *(cell(key, summary[m][key]) for m in ("frozen", "compensated")))
    if "contacts" in summary["compensated"]:  # SPEC §19: pairs nearer than the margin
        def contacts(m: str) -> str:
            found = summary[m]["contacts"]
            if not found:
                return "[green]none[/]"
            return "[red]" + ", ".join(f"{k} {v['first']:.3f}–{v['last']:.3f} s"
                                       for k, v in found.items()) + "[/]"

        table.add_row("bodies within the margin", contacts("frozen"), contacts("compensated"))
    if "task_tracking" in summary:
        tr = summary["task_tracking"]
        table.add_row(label("task_tracking.max"), "—",
                      format_value("task_tracking.max", tr["max"]))
        table.add_row(label("task_tracking.rms"), "—",
                      format_value("task_tracking.rms", tr["rms"]))
    if summary["push"] is not None:
        p = summary["push"]
        table.caption = (f"push: {p['accel']:.2f} m/s² peak, {p['t_start']:.3f} s + "
                         f"{p['duration']:.2f} s; written to {out}")
    else:
        table.caption = f"written to {out}"
    return table


@app.command("sweep")
def sweep_command(
    sweep: Annotated[str | None, typer.Argument(
        help="A built-in sweep's name or a sweep file (docs: guide/sweeps); none: list the built-ins.")
    ] = None,
    out: OutOpt = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="A Dask scheduler's address, tcp://host:8786 [default: the "
                            "sweep's [run] scheduler, else a local cluster].")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", min=1, help="Local cluster: worker processes [default: [run] workers].")
    ] = None,
    force: Annotated[bool, typer.Option(
        "--force", help="Replace another sweep's results in --out; allow grids over 10⁷.")
    ] = False,
    debug: DebugOpt = False,
) -> None:
    """Plan every combination of a grid of scenario values on Dask; write results.parquet
    and figures/envelope.png. Run again with the same --out: plans only what is missing."""
    import signal

    from .sweeps import builtin_sweeps

    # An interrupt stops the sweep (what is written stays, a rerun resumes), even when this
    # process was started with SIGINT ignored, as background jobs of a script are.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if sweep is None:
        for name, description in builtin_sweeps().items():
            console.print(f"[bold]{name:<16}[/] {description}", highlight=False, soft_wrap=True)
        return
    try:
        from .sweeps import read_sweep
        from .sweeps.run import read_results, run_sweep

        spec = read_sweep(sweep, force=force)
        out_dir = out if out is not None else Path("runs") / spec.name
        stats = run_sweep(spec, out_dir, scheduler=scheduler, workers=workers, force=force)
        table = read_results(out_dir)
        from .sweeps.envelope import envelope

        (out_dir / "figures").mkdir(exist_ok=True)
        friction = (spec.base.get("stability") or {}).get("friction")
        envelope(table, spec.fields, f"{spec.name}: {len(table)} plans", friction).savefig(
            out_dir / "figures" / "envelope.png", dpi=120)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    feasible = int(table["feasible"].sum())
    console.print(f"sweep {spec.name}: {stats['combinations']} combinations, planned "
                  f"{stats['planned']} now ({stats['already']} already there) in "
                  f"{stats['seconds']:.1f} s; {feasible} feasible; written to {out_dir}",
                  highlight=False, soft_wrap=True)


@app.command("report")
def report_command(
    run_dir: Annotated[Path, typer.Argument(help="A directory written by `ballast plan`, "
                                              "`ballast estop` or `ballast sweep`.")],
    other: Annotated[Path | None, typer.Argument(help="A second plan directory: one page "
                                                      "comparing the two.")] = None,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="The page [default: "
                                             "RUN_DIR/report.html, or "
                                             "RUN_DIR/compare-OTHER.html].")] = None,
    debug: DebugOpt = False,
) -> None:
    """Write one self-contained HTML page: of a plan (summary with units, spans, the robot
    animated in 3D, the ZMP, each analysis it has, MuJoCo's results), of an e-stop analysis,
    of a sweep's envelope, or of two plans compared (`ballast report RUN_A RUN_B`)."""
    try:
        from .report import write_report

        path = write_report(run_dir, out, other)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    console.print(f"report written to {path} ({path.stat().st_size / 1e6:.1f} MB)",
                  highlight=False, soft_wrap=True)


@app.command("export")
def export_command(
    run_dir: Annotated[Path, typer.Argument(help="A plan directory (`ballast plan --out`, or an "
                                                 "e-stop response's from `ballast estop`).")],
    fmt: Annotated[str, typer.Option("--format", "-f", help="mcap or sqlite3 (a rosbag2 folder), "
                                     "or yaml (the FollowJointTrajectory goal).")] = "mcap",
    out: Annotated[Path | None, typer.Option("--out", "-o", help="The bag folder [default: "
                                             "RUN_DIR/bag] or YAML file [RUN_DIR/trajectory.yaml]."
                                             )] = None,
    rate: Annotated[float, typer.Option("--rate", help="[Hz] of /joint_states, /odom, /tf and "
                                        "the ZMP topics.")] = 100.0,
    start_time: Annotated[int, typer.Option("--start-time", help="[ns] the first message's "
                                            "stamp.")] = 0,
    topics: Annotated[str | None, typer.Option("--topics", help="Comma-separated topics to "
                                               "write [default: all; docs: guide/bags lists them].")] = None,
    debug: DebugOpt = False,
) -> None:
    """Write a plan as a ROS 2 bag (MCAP or SQLite 3) that Foxglove, RViz and `ros2 bag play`
    open, or its /joint_trajectory as a FollowJointTrajectory goal in YAML (docs: guide/bags)."""
    try:
        from .ros.bag_writer import export_plan

        path = export_plan(run_dir, out, fmt=fmt, rate=rate, start_time=start_time,
                           topics=None if topics is None else tuple(
                               t.strip() for t in topics.split(",") if t.strip()))
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) if path.is_dir() \
        else path.stat().st_size
    console.print(f"{'bag' if path.is_dir() else 'goal'} written to {path} ({size / 1e6:.2f} MB)",
                  highlight=False, soft_wrap=True)


def _estop_parameters(sc, decel, jerk, latency, triggers, at):
    """The stop's parameters: the flags over ``[estop]`` over its defaults, checked (docs: guide/estop).

    Raises
    ------
    ScenarioError
        One line naming the flag (or key) and what is allowed.
    """
    from .scenario.schema import EStopSpec

    spec = sc.estop or EStopSpec()
    values = {"decel": spec.decel if decel is None else decel,
              "jerk": spec.jerk if jerk is None else jerk,
              "latency": spec.latency if latency is None else latency,
              "triggers": spec.triggers if triggers is None else triggers}
    for key in ("decel", "jerk"):
        if not values[key] > 0.0:
            raise ScenarioError(f"{sc.name}: --{key} (estop.{key}): must be > 0, got "
                                f"{values[key]:g}")
    if values["latency"] < 0.0:
        raise ScenarioError(f"{sc.name}: --latency (estop.latency): must be >= 0 s, got "
                            f"{values['latency']:g}")
    if values["triggers"] < 1:
        raise ScenarioError(f"{sc.name}: --triggers (estop.triggers): must be >= 1, got "
                            f"{values['triggers']}")
    return values


@app.command("estop")
def estop_command(
    scenario: ScenarioArg = "paper",
    out: OutOpt = None,
    decel: Annotated[float | None, typer.Option(
        "--decel", help="The brake's deceleration [m/s²] [default: [estop] decel, 3].")] = None,
    jerk: Annotated[float | None, typer.Option(
        "--jerk", help="How fast the brake builds up [m/s³] [default: [estop] jerk, 30].")] = None,
    latency: Annotated[float | None, typer.Option(
        "--latency", help="From the trigger until the arm's controller knows [s] [default: "
                          "[estop] latency, 0.05].")] = None,
    triggers: Annotated[int | None, typer.Option(
        "--triggers", help="Trigger times over the moving part [default: [estop] triggers, "
                           "60].")] = None,
    find_decel: Annotated[bool, typer.Option(
        "--find-decel", help="Search each response's hardest tip-free deceleration.")] = False,
    at: Annotated[float | None, typer.Option(
        "--at", help="Plan the one trigger at this time [s]; writes DIR/<response>/.")] = None,
    debug: DebugOpt = False,
) -> None:
    """What happens when an emergency stop fires at any moment of the drive (docs: guide/estop): the
    frozen, reactive (causal) and planned arm at every trigger; estop.csv, estop.json,
    figures/estop.png, worst/<response>/plan.csv. Exit 3 when the reactive arm tips."""
    try:
        from .estop.analysis import analyse, write_estop
        from .estop.responses import EStop
        from .levels import plan
        from .output.io import check_replaceable
        from .validation import load_scenario

        sc = load_scenario(scenario)
        values = _estop_parameters(sc, decel, jerk, latency, triggers, at)
        out_dir = out if out is not None else Path("runs") / sc.name / "estop"
        check_replaceable(out_dir)
        drive = plan(sc)
        stop = EStop(values["decel"], values["jerk"], values["latency"])
        start, end = sc.solver.rest, sc.solver.rest + drive.motion_time
        if stop.latency >= drive.motion_time:
            raise ScenarioError(f"{sc.name}: --latency (estop.latency): {stop.latency:g} s is "
                                f"not shorter than the drive's motion ({drive.motion_time:.3f} s)")
        if at is not None and not start < at < end:
            raise ScenarioError(f"{sc.name}: --at: {at:g} s is outside the moving part of the "
                                f"drive, ({start:.3f}, {end:.3f}) s")
        times = [at] if at is not None else values["triggers"]
        with bar("e-stop triggers: responses", err_console) as progress:
            analysis = analyse(drive, stop, times, find_decel=find_decel, progress=progress)
        chosen = None
        if at is not None:
            chosen = dict(analysis.worst)
        write_estop(analysis, drive, out_dir, at=chosen)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    console.print(_estop_table(analysis.summary(), analysis, out_dir))
    if analysis.reactive_tips:
        raise typer.Exit(EXIT_INFEASIBLE)


def _estop_table(summary: dict, analysis, out: Path) -> Table:
    table = Table(title=f"ballast estop: {summary['decel']:g} m/s², {summary['jerk']:g} m/s³, "
                        f"latency {summary['latency'] * 1e3:g} ms, {summary['triggers']} triggers")
    for col in ("arm", label("worst_trigger"), "min stability degree",
                label("max_outside_valid"), label("max_outside_stable"), "tips at",
                label("hardest_decel")):
        table.add_column(col)
    for name, r in summary["responses"].items():
        tips = sum(row["tipped"] for row in analysis.rows if row["response"] == name)
        hardest = r.get("hardest_decel", "—")
        if hardest is None:
            hardest = "tips at any"
        elif not isinstance(hardest, str):
            hardest = ("≥ " if r.get("hardest_decel_at_cap") else "") + \
                format_value("hardest_decel", hardest)
        table.add_row(name, format_value("worst_trigger", r["worst_trigger"]),
                      format_value("min_degree", r["min_degree"]),
                      format_value("max_outside_valid", r["max_outside_valid"]),
                      format_value("max_outside_stable", r["max_outside_stable"]),
                      f"[red]{tips}[/] of {summary['triggers']}" if tips else
                      f"0 of {summary['triggers']}", hardest)
    table.caption = f"written to {out}"
    return table


@app.command("online")
def online_command(
    scenario: ScenarioArg = "paper-online",
    out: OutOpt = None,
    horizon: Annotated[float | None, typer.Option(
        "--horizon", help="How far ahead the drive is known [s] [default: [online] horizon, "
                          "1.6].")] = None,
    rate: Annotated[float | None, typer.Option(
        "--rate", help="Cycles per second [Hz] [default: [online] rate, 100].")] = None,
    controller: Annotated[str, typer.Option(
        "--controller", help="online: the stabiliser; preview: Kajita's preview control in "
                             "its place.")] = "online",
    verify: Annotated[bool, typer.Option(
        "--verify", help="MuJoCo is the plant, in a closed loop (extra 'sim'); writes "
                         "verify.json.")] = False,
    figures: Annotated[bool, typer.Option(help="Write the figures.")] = True,
    debug: DebugOpt = False,
) -> None:
    """Run the drive through the online stabiliser, cycle by cycle, the drive revealed a
    horizon ahead (docs: guide/online): plan.csv of the executed motion, online.json (per-cycle solve
    times, the frozen arm, preview control and the offline plan compared), figures/.
    Exit 3 when the robot tips."""
    try:
        from .online.outputs import write_online
        from .online.run import run_online
        from .output.io import check_replaceable
        from .validation import load_scenario

        sc = load_scenario(scenario)
        out_dir = out if out is not None else Path("runs") / sc.name / "online"
        check_replaceable(out_dir)
        plant_for = None
        if verify:
            from .sim.closed_loop import MujocoPlant

            plant_for = partial(MujocoPlant, sc)
        with bar("online: cycles", err_console) as progress:
            result = run_online(sc, horizon=horizon, rate=rate, controller=controller,
                                plant_for=plant_for, progress=progress)
        ver = None if plant_for is None else result.plant.verification(result)
        write_online(result, out_dir, figures=figures)
        if ver is not None:
            ver.write(out_dir, figures=figures)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    summary = result.summary()
    console.print(_online_table(summary, out_dir))
    replay = None if ver is None else ver.summary()["compensated"]
    # exit 3 when the executed ZMP leaves the support, or MuJoCo lifts a wheel or tips (the
    # rule of ballast verify)
    if summary["tipped"] or (replay is not None and (replay["tipped"] or replay["lift_off"])):
        raise typer.Exit(EXIT_INFEASIBLE)


def _online_table(summary: dict, out: Path) -> Table:
    table = Table(title=f"ballast online {summary['scenario']}: H = {summary['horizon']:g} s, "
                        f"{summary['rate']:g} Hz, {summary['cycles']} cycles")
    for col in ("arm", "min stability degree", label("max_outside_valid"), "tipped",
                "cycle p50 / p99"):
        table.add_column(col)
    rows = {summary["controller"]: summary} | summary["compare"]
    for name in ("frozen", "preview", "online", "offline"):
        if name not in rows:
            continue
        r = rows[name]
        cyc = r.get("cycle_seconds")
        if r.get("failed"):
            table.add_row(name, "[red]no ZMP[/]", "—", "[red]yes[/]", "—")
            continue
        table.add_row(name, format_value("min_degree", r["min_degree"]),
                      format_value("max_outside_valid", r["max_outside_valid"]),
                      "[red]yes[/]" if r["tipped"] else "no",
                      "—" if cyc is None else f"{cyc['p50'] * 1e3:.1f} / {cyc['p99'] * 1e3:.1f} ms")
    table.caption = f"written to {out}"
    return table


_ROS = {"allow_extra_args": True, "ignore_unknown_options": True}


def _ros_args(ctx: typer.Context) -> list[str]:
    """What follows ``--ros-args`` (ROS 2's own arguments: ``-p name:=value``, remappings)."""
    extra = list(ctx.args)
    if extra and extra[0] == "--ros-args":
        extra = extra[1:]
    elif extra:
        raise ScenarioError(f"unexpected arguments {' '.join(extra)}; ROS 2 arguments follow "
                            "--ros-args (e.g. --ros-args -p horizon:=1.2)")
    return extra


@app.command("node", context_settings=_ROS)
def node_command(
    ctx: typer.Context,
    scenario: ScenarioArg = "late-brake",
    debug: DebugOpt = False,
) -> None:
    """Run the online stabiliser as a ROS 2 node (docs: guide/node; extra 'ros2'), until
    interrupted. Parameters follow --ros-args: horizon, rate, stale_after, the topic names,
    joint_names, use_sim_time, ... Exit 2 on a bad parameter."""
    try:
        from .node.stabiliser_node import run_node
        from .validation import load_scenario

        args = _ros_args(ctx)
        code = run_node(load_scenario(scenario), args)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    raise typer.Exit(code)


@app.command("sim-robot", context_settings=_ROS)
def sim_robot_command(
    ctx: typer.Context,
    scenario: ScenarioArg = "late-brake",
    out: OutOpt = None,
    estop_at: Annotated[float | None, typer.Option(
        "--estop-at", help="Fire the e-stop at this time [s] (the brake of [estop]).")] = None,
    wait: Annotated[float, typer.Option(
        "--wait", help="How long to wait for the node at start and for each cycle's "
                       "trajectory [s, wall clock].")] = 60.0,
    debug: DebugOpt = False,
) -> None:
    """A simulated robot for `ballast node` (MuJoCo; extra 'ros2'): publishes /odom,
    /joint_states, /clock and the drive ahead, tracks the arm's trajectory, records an MCAP
    bag (OUT/bag) and sim_robot.json. Exit 3 when the robot tips."""
    try:
        from .node.sim_robot import print_summary, run_sim_robot
        from .output.io import check_not_a_file
        from .validation import load_scenario

        args = _ros_args(ctx)
        sc = load_scenario(scenario)
        out_dir = out if out is not None else Path("runs") / sc.name / "node"
        check_not_a_file(out_dir)
        summary = run_sim_robot(sc, out_dir, estop_at=estop_at, wait=wait, ros_args=args)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    print_summary(summary, out_dir, console)
    if summary["tipped"]:
        raise typer.Exit(EXIT_INFEASIBLE)


@app.command("scenarios")
def scenarios_command() -> None:
    """List the built-in scenarios, one line each."""
    from .scenario import builtin_scenarios

    for name, description in builtin_scenarios().items():
        console.print(f"[bold]{name:<16}[/] {description}", highlight=False, soft_wrap=True)


@app.command("schema")
def schema_command(
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write the schema to this file instead of printing it.")] = None,
) -> None:
    """Print the scenario file's JSON Schema (draft 2020-12), for editors that complete and
    check TOML against one (Even Better TOML / taplo: put `#:schema ./scenario.schema.json`
    on a scenario's first line)."""
    import json

    from .scenario.schema import scenario_json_schema

    text = json.dumps(scenario_json_schema(), indent=2) + "\n"
    if out is None:
        sys.stdout.write(text)
        return
    out.write_text(text)
    console.print(f"written {out}")


@app.command("init")
def init_command(
    scenario: Annotated[Path, typer.Argument(help="The scenario file to write (.toml).")],
    urdf: Annotated[str, typer.Option(
        "--urdf", help="A URDF path, a package:// URI or an example-robot-data robot's name "
                       "(tiago, tiago_dual, pr2, ur5, ...).")],
    endpoint: Annotated[str | None, typer.Option(
        "--endpoint", help="The endpoint link [default: the end of the longest arm].")] = None,
    payload: Annotated[float | None, typer.Option(
        "--payload", help="A point mass at the endpoint [kg].")] = None,
    base_link: Annotated[str | None, typer.Option(
        "--base-link", help="The link whose frame is O' [default: the URDF's root].")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite SCENARIO.")] = False,
    debug: DebugOpt = False,
) -> None:
    """Write a commented scenario for a robot from its URDF, and check it by planning it."""
    from .init import init_scenario, report_lines

    try:
        result = init_scenario(scenario, urdf, endpoint=endpoint, payload=payload,
                               base_link=base_link, force=force)
    except (BallastError, OSError) as exc:
        _fail(exc, debug)
    for line in report_lines(result):
        console.print(escape(line), highlight=False, soft_wrap=True)
    if not result.feasible:
        raise typer.Exit(EXIT_INFEASIBLE)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default: the process arguments); returns the exit status."""
    try:
        app(args=argv, prog_name="ballast")  # standalone: usage errors exit 2, one message
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
