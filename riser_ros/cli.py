"""The ``riser`` command: offline work with the solver core, no ROS needed.

    riser modes CONFIG [--set key=value ...] [--json] [-n N]
    riser static CONFIG [--set ...] [--json]
    riser sim CONFIG [--set ...] [--duration S] [--current SPEED[,DIR][@T]] [--flow Q[@T]]
              [--vessel-offset X,Y[@T]] [--live [--realtime-factor R]] [--json]
    riser analyze RECORDING [--out DIR] [--csv TOPIC] [--compare OTHER] [--json]
    riser replay RECORDING [--publish | --live [--host H] [--port P]] [--rate K] [--json]
    riser repair RECORDING [--out DIR | --in-place] [--json]
    riser fatigue RECORDING [--sn-curve F1] [--environment seawater_cp] [--scf 1] [--dff 1]
              [--json]
    riser sweep SWEEP.yaml [--scheduler tcp://HOST:8786] [--workers N] [--out DIR] [--record]
              [--resume] [--json]
    riser compile [CONFIG ...] [--set key=value ...]

Signals: SIGINT or SIGTERM ends a command with 130 or 143; ``riser sim`` first finishes the
recording it has begun, and ignores further signals while it does.

Over 400 lines on purpose: one parser and the thin handler of each of the nine subcommands
(each reads its flags and calls the library); one module keeps the flags, their help and the
exit statuses in one place.
"""

from __future__ import annotations

if __name__ == "__main__":  # run as a program: Ctrl-C during the imports ends it quietly
    from .ros import startup

import argparse
import contextlib
import json
import math
import os
import signal
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .model import (ConfigError, InputEvent, NonFiniteStateError, Riser, RunResult, Simulator,
                    load_config, parse_event, run_simulation, summarise)
from .model.config import LiveConfig
from .model.runs import MAX_CASES, MAX_SAMPLE_BYTES, MAX_STEPS, check_run_size

#: The declared live.* defaults (riser replay --live's --host and --port).
_LIVE = LiveConfig()


def _load(args: argparse.Namespace):
    return load_config(args.config, args.set or [])


def _emit(args: argparse.Namespace, data: dict[str, Any], text: str) -> None:
    if args.json:
        json.dump(data, sys.stdout, indent=None)
        sys.stdout.write("\n")
    else:
        print(text)


def cmd_modes(args: argparse.Namespace) -> int:
    cfg = _load(args)
    riser = Riser(cfg)
    freqs = riser.natural_frequencies(args.n)
    data = {"frequencies_hz": freqs.tolist(), "flow_rate_m3s": cfg.flow.rate,
            "critical_flow_speed_ms": riser.critical_flow_speed(),
            "n_elements": cfg.solver.n_elements}
    lines = [f"{'mode':>4}  {'f [Hz]':>10}  {'T [s]':>9}"]
    lines += [f"{i + 1:>4}  {f:10.5f}  {1 / f:9.4f}" for i, f in enumerate(freqs)]
    lines.append(f"divergence flow speed U_cd = {data['critical_flow_speed_ms']:.4g} m/s")
    _emit(args, data, "\n".join(lines))
    return 0


def cmd_static(args: argparse.Namespace) -> int:
    cfg = _load(args)
    st = Simulator(cfg, start="rest").static_state()   # with the configured top offset
    i = int(np.argmax(np.hypot(st.displacement[:, 0], st.displacement[:, 1])))
    m = np.hypot(st.bending_moment[:, 0], st.bending_moment[:, 1])
    j = int(np.argmax(m))
    data = {"elevation_m": st.elevation.tolist(), "displacement_m": st.displacement.tolist(),
            "bending_moment_Nm": st.bending_moment.tolist(),
            "effective_tension_N": st.effective_tension.tolist(),
            "wall_tension_N": st.wall_tension.tolist(), "stress_Pa": st.stress.tolist()}
    text = (f"static state, {cfg.solver.n_elements} elements\n"
            f"  max horizontal displacement {np.hypot(*st.displacement[i, :2]):.5g} m at z = "
            f"{st.elevation[i]:.4g} m\n"
            f"  max bending moment {m[j]:.5g} N m at z = {st.elevation[j]:.4g} m\n"
            f"  effective tension {st.effective_tension.min():.6g} .. "
            f"{st.effective_tension.max():.6g} N\n"
            f"  top axial displacement {st.displacement[-1, 2]:.5g} m\n"
            f"  max fibre stress {st.stress.max() / 1e6:.5g} MPa")
    _emit(args, data, text)
    return 0


def _sim_progress(duration: float, enabled: bool):
    """The ``progress(sim, done=False)`` hook of run_simulation: a TextProgress bar of the
    simulated seconds [s] (its rate is the real-time factor), noting the largest horizontal
    displacement [m]; None when not ``enabled`` (then the analysis package is not loaded)."""
    if not enabled:
        return None
    from .analysis.progress import TextProgress
    bar = TextProgress(duration, "riser sim", period=0.5, unit="s")

    def progress(sim: Simulator, done: bool = False) -> None:
        d = sim.displacements
        bar.update(sim.time, f"max|u,v| = {np.hypot(d[:, 0], d[:, 1]).max():.4g} m")
        if done:
            bar.close()

    return progress


def scenario_events(path: Path, duration: float) -> list[InputEvent]:
    """The input events a node would see from ``riser_scenario`` playing ``path``: the
    schedule sampled at its publish rate, each change a step (as the published messages)."""
    from .model.runs import load_scenario
    sc = load_scenario(path)
    events: list[InputEvent] = []
    last_c = last_q = last_o = None
    for k in range(int(math.floor(duration * sc.rate)) + 1):
        t = k / sc.rate
        c, q = sc.at(t)
        o = sc.offset_at(t)
        if o is not None and o != last_o:
            events.append(InputEvent(t, "vessel_offset", o))
            last_o = o
        if c is not None and c != last_c:
            events.append(InputEvent(t, "current", c))
            last_c = c
        if q is not None and q != last_q:
            events.append(InputEvent(t, "flow", (q,)))
            last_q = q
    return events


def _sim_recording(cfg, args: argparse.Namespace):
    """The recording of a ``riser sim`` run, or None."""
    record = cfg.recording.enabled if args.record is None else args.record
    if not record:
        return None
    from .recording.sim_recording import SimRecording
    return SimRecording(cfg, Riser(cfg).z, name=args.name, directory=args.directory)


def _sim_live(cfg, args: argparse.Namespace):
    """The live view of a ``riser sim --live`` run (riser_ros.live.sim.LiveSim), or None;
    its address goes to stderr."""
    if args.realtime_factor is not None and not args.live:
        raise ValueError("--realtime-factor paces the live view: give --live too")
    if not args.live:
        return None
    from .live.sim import LiveSim
    live = LiveSim(cfg, Riser(cfg).z,
                   1.0 if args.realtime_factor is None else args.realtime_factor)
    print(f"riser sim: live on {live.url} (Foxglove: Open connection)", file=sys.stderr,
          flush=True)
    return live


def _hooks(*hooks):
    """One run_simulation hook calling each of ``hooks`` (None ones left out) in turn."""
    hooks = [h for h in hooks if h is not None]
    if not hooks:
        return None

    def call(*args) -> None:
        for h in hooks:
            h(*args)
    return call


def cmd_sim(args: argparse.Namespace) -> int:
    cfg = _load(args)
    # refused before a recording or anything else starts (run_simulation checks it too)
    check_run_size(cfg.solver.n_elements, cfg.solver.dt, args.duration, args.sample_rate,
                   args.max_steps, args.max_memory * 2**20)
    events: list[InputEvent] = [parse_event("current", s) for s in args.current or []]
    events += [parse_event("flow", s) for s in args.flow or []]
    events += [parse_event("vessel_offset", s) for s in args.vessel_offset or []]
    if args.scenario:
        events += scenario_events(args.scenario, args.duration)
    progress = _sim_progress(args.duration, enabled=not args.quiet)
    live = _sim_live(cfg, args)
    rec = None
    try:
        # the recording is begun whole or not at all: a signal waits until it is
        # (milliseconds), then the finally below finishes it
        with _signals_deferred():
            rec = _sim_recording(cfg, args)
        result: RunResult = run_simulation(
            cfg, args.duration, events, sample_rate=args.sample_rate, progress=progress,
            on_sample=_hooks(live and live.on_sample, rec and rec.on_sample),
            on_event=_hooks(live and live.on_event, rec and rec.on_event),
            live_fatigue=False,    # the recording counts fatigue live on the samples it takes
            max_steps=args.max_steps, max_bytes=args.max_memory * 2**20,
            kernel_compile="background")   # a cold Numba cache: start on numpy at once
    finally:
        try:
            status = rec.close() if rec is not None else None
        finally:
            if live is not None:
                live.close()
    summary = summarise(cfg, result)
    summary["recording"] = None if rec is None else str(
        rec.recorder.path if len(rec.recorder.paths) == 1
        else rec.recorder.directory)   # a split run: its directory
    if status is not None and (status.error or status.dropped):
        summary["recording_error"] = status.error
        summary["recording_dropped"] = status.dropped
    failed = status is not None and status.error is not None
    if failed and not Path(summary["recording"]).exists():
        summary["recording"] = None            # removed: it held no whole tick
    text = [f"riser sim: {summary['duration_s']:.3f} s simulated in {summary['steps']} steps, "
            f"{summary['wall_s']:.2f} s wall ({summary['realtime_factor']:.1f}x real time)",
            f"  statistics skip the first {summary['transient_s']:.3g} s"]
    for d in ("inline", "crossflow"):
        f, mode = summary["dominant_frequency_hz"][d], summary["dominant_mode"][d]
        text.append(f"  {d:9s} max displacement {summary['max_displacement_m'][d]:.5g} m"
                    + ("" if f is None else f", dominant {f:.4g} Hz, mode {mode}"))
    text.append(f"  max bending moment {summary['max_bending_moment_Nm']:.5g} N m, "
                f"max stress {summary['max_stress_Pa'] / 1e6:.5g} MPa")
    for w in summary.get("warnings", []):
        text.append(f"  warning: {w}")
    if summary["recording"]:
        text.append(f"  recording: {summary['recording']}")
    _emit(args, summary, "\n".join(text))
    if failed:   # the run is printed, but what it was asked to record is not all there
        print(f"riser sim: error: the recording failed: {status.error}", file=sys.stderr)
        return 1
    return 0


def shipped_configs() -> list[Path]:
    """The installed parameter files ``share/riser_ros/config/*.yaml`` (pip and colcon
    installs; a checkout's ``config/``), those with a ``ros__parameters`` section."""
    pkg = Path(__file__).resolve().parent
    for folder in (pkg.parents[3] / "share" / "riser_ros" / "config",
                   Path(sys.prefix) / "share" / "riser_ros" / "config", pkg.parent / "config"):
        files = sorted(f for f in folder.glob("*.yaml") if "ros__parameters" in f.read_text())
        if files:
            return files
    return []


#: The variants ``riser compile`` compiles each config in (the kernel's arguments may differ
#: with the hooks: each variant goes through the Simulator's own compile path). VIV on, with
#: its custom coefficients: a named set would refuse a config of another C_D, and the
#: kernel's arguments do not depend on the coefficients' values.
COMPILE_VARIANTS = ((), ("viv.enabled=true", "viv.coefficients=custom"))


def cmd_compile(args: argparse.Namespace) -> int:
    import time

    from .model.solver.kernel_cache import cache_directory
    configs = list(args.config) or shipped_configs()
    if not configs:
        raise ValueError("no config given and none installed (share/riser_ros/config)")
    print(f"riser compile: Numba's cache of the step kernel is {cache_directory()}")
    for path in configs:
        for variant in COMPILE_VARIANTS:
            cfg = load_config(path, list(variant) + list(args.set or []) +
                              ["solver.kernel=compiled"])
            t0 = time.perf_counter()
            sim = Simulator(cfg, start="rest", kernel_compile="wait")
            if sim.kernel != "compiled":
                raise ValueError(f"{path}: the compiled kernel is not available (is numba "
                                 "installed?)")
            print(f"  {path} {' '.join(variant) or '(as it is)'}: ready in "
                  f"{time.perf_counter() - t0:.1f} s")
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import analyze, format_summary
    out = args.out or str(Path(args.recording if Path(args.recording).is_dir()
                               else Path(args.recording).parent) / "analysis")
    summary = analyze(args.recording, out, topics_csv=tuple(args.csv or ()),
                      compare=args.compare, progress=not args.quiet, plots=not args.no_plots,
                      transient=args.transient, transfer_input=args.input,
                      transfer_response=args.response)
    _emit(args, summary, format_summary(summary) + f"\n  written to {out}/")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    if args.live and args.publish:
        raise ValueError("--live and --publish: give one")
    if args.live:
        from .live.replay import serve_recording

        def started(server) -> None:
            print(f"riser replay: live on {server.url} (Foxglove: Open connection)",
                  file=sys.stderr, flush=True)
        live = LiveConfig(enabled=True, host=args.host, port=args.port)   # checks them
        n = serve_recording(args.recording, rate=args.rate, host=live.host, port=live.port,
                            on_start=started)
        _emit(args, {"served": n}, f"riser replay: served {n} messages")
        return 0
    if args.publish:
        from .ros.player import play
        n = play(args.recording, rate=args.rate)
        _emit(args, {"published": n}, f"riser replay: published {n} messages")
        return 0
    from .analysis.replay import replay
    report = replay(args.recording).as_dict()
    lines = [f"riser replay ({report['source']}): {report['samples_compared']} samples over "
             f"{report['duration_s']:.3f} s, {report['inputs_applied']} inputs applied, "
             f"rejected {report['inputs_rejected'] or 'none'}"]
    for topic, d in report["max_abs_difference"].items():
        lines.append(f"  {topic:16s} max |difference| {d:.3e} "
                     f"({report['max_relative_difference'][topic]:.3e} relative)")
    _emit(args, report, "\n".join(lines))
    return 0


def cmd_repair(args: argparse.Namespace) -> int:
    from .recording.repair import repair_recording
    result = repair_recording(args.recording, out=args.out, in_place=args.in_place)
    _emit(args, result.as_dict(), result.summary_line())
    return 0


def cmd_fatigue(args: argparse.Namespace) -> int:
    from .analysis.dataset import load_dataset
    from .analysis.fatigue import fatigue_of
    from .analysis.report import format_fatigue
    from .analysis.summary import json_ready
    ds = load_dataset(args.recording, progress=not args.quiet)
    over = {f"fatigue.{k}": v for k, v in (("sn_curve", args.sn_curve),
                                           ("environment", args.environment),
                                           ("scf", args.scf), ("dff", args.dff))
            if v is not None}
    if args.sn_curve is not None:
        over["fatigue.sn_user"] = []
    result = fatigue_of(ds, ds.config.replace(**over), transient=args.transient)
    if result is None:
        raise ValueError(f"{args.recording}: no bending moments to count (two samples or "
                         "more after the transient)")
    data = json_ready({"recording": ds.source, **result.as_dict()})
    _emit(args, data, f"riser fatigue ({ds.source}):\n" + format_fatigue(data))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import format_report, load_sweep, sweep_and_report
    sweep = load_sweep(args.sweep, max_cases=args.max_cases)   # every check before anything runs
    if args.workers is not None:
        cores = os.cpu_count() or 1
        if args.scheduler is not None:
            raise ValueError("--workers is for the local cluster; the scheduler's cluster has "
                             "the workers its `dask worker` processes started")
        if not 1 <= args.workers <= cores:
            raise ValueError(f"--workers must be 1 to {cores} (the cores of this machine), "
                             f"got {args.workers}")
    out = args.out or Path("sweeps") / args.sweep.stem
    summary = sweep_and_report(sweep, out, workers=args.workers, scheduler=args.scheduler,
                               record=args.record, resume=args.resume,
                               progress=not args.quiet, plots=not args.no_plots)
    _emit(args, summary, format_report(summary))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="riser", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    def with_config(name: str, help_: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_)
        p.add_argument("config", type=Path, help="ROS 2 parameter file (e.g. config/riser.yaml)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a parameter, e.g. --set riser.top_tension=1200")
        p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
        return p

    p = with_config("modes", "natural frequencies (with the Coriolis term when flow.rate != 0)")
    p.add_argument("-n", type=int, default=10, help="number of modes [-]")
    p.set_defaults(func=cmd_modes)
    p = with_config("static", "static state under the configured current and flow")
    p.set_defaults(func=cmd_static)
    p = sub.add_parser("compile", help="compile the step kernel into Numba's cache (for the "
                                       "shipped configs, each also with VIV on), so that no "
                                       "start waits for it")
    p.add_argument("config", type=Path, nargs="*",
                   help="parameter files (default: the installed config/*.yaml)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter in each of them")
    p.set_defaults(func=cmd_compile)
    p = with_config("sim", "time-domain run with a steady or stepped current and flow rate")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time [s]")
    p.add_argument("--current", action="append", metavar="SPEED[,DIR][@T]",
                   help="current speed [m/s], direction [deg] from time T [s]; repeatable")
    p.add_argument("--flow", action="append", metavar="Q[@T]",
                   help="flow rate [m^3/s] from time T [s]; repeatable")
    p.add_argument("--vessel-offset", action="append", metavar="X,Y[@T]",
                   help="mean offset of the top pin x, y [m] from time T [s], reached over "
                        "top.ramp_time; repeatable")
    p.add_argument("--scenario", type=Path, metavar="FILE",
                   help="a scenario YAML (config/scenario.yaml): its current and flow "
                        "schedule as riser_scenario would publish it")
    p.add_argument("--sample-rate", type=float, default=50.0,
                   help="output samples per simulated second [Hz] (the node's publish rate)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--record", dest="record", action="store_true", default=None,
                   help="write an MCAP recording (default: recording.enabled)")
    p.add_argument("--no-record", dest="record", action="store_false")
    p.add_argument("--max-steps", type=float, default=MAX_STEPS, metavar="N",
                   help=f"refuse a run of more solver steps (default {MAX_STEPS:.3g})")
    p.add_argument("--max-memory", type=float, default=MAX_SAMPLE_BYTES / 2**20, metavar="MIB",
                   help="refuse a run whose samples need more memory [MiB] (default "
                        f"{MAX_SAMPLE_BYTES / 2**20:.0f})")
    p.add_argument("--name", help="run name (default riser_sim_<date>_<time>)")
    p.add_argument("--directory", help="where runs/<name>/ goes (default recording.directory)")
    p.add_argument("--live", action="store_true",
                   help="serve the run's topics to Foxglove over WebSocket on live.host:"
                        "live.port (ws://127.0.0.1:8765 by default) as it runs")
    p.add_argument("--realtime-factor", type=float, metavar="R",
                   help="with --live: simulated / wall time [-] (default 1; 0: unpaced)")
    p.set_defaults(func=cmd_sim)
    p = sub.add_parser("analyze", help="replay analysis of a recording: summary, plots, CSV")
    p.add_argument("recording", help="a .mcap file or its run directory")
    p.add_argument("--out", help="output directory (default <run>/analysis)")
    p.add_argument("--csv", action="append", metavar="TOPIC",
                   help="export a topic to CSV (displacements, bending_moments, tension, "
                        "current, flow_rate, top_tension, vessel_offset or all); repeatable")
    p.add_argument("--compare", metavar="OTHER", help="a second recording to compare with")
    p.add_argument("--transient", type=float, help="start-up skipped [s] (default: config)")
    p.add_argument("--input", help="transfer-function input: current_speed, flow_rate, "
                                   "top_tension, top_x, top_y (top motion), "
                                   "top_wall_tension (the recorded wall tension at the top: "
                                   "riser.tension_amplitude) (default: the first that "
                                   "varies)")
    p.add_argument("--response", default="inline",
                   help="transfer-function response: inline, crossflow, x or y")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--json", action="store_true", help="the summary as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_analyze)
    p = sub.add_parser("replay", help="re-run a recording's inputs through the solver and "
                                      "compare, or --publish it onto ROS topics")
    p.add_argument("recording", help="a .mcap file or its run directory")
    p.add_argument("--publish", action="store_true",
                   help="play the recording onto ROS topics paced by log time")
    p.add_argument("--live", action="store_true",
                   help="serve the recording to Foxglove over WebSocket, paced by log time")
    p.add_argument("--host", default=_LIVE.host,
                   help=f"with --live: address to bind (default {_LIVE.host}: this machine "
                        "only)")
    p.add_argument("--port", type=int, default=_LIVE.port,
                   help=f"with --live: TCP port (default {_LIVE.port}; 0: a free one)")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed factor [-]")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser("repair", help="rewrite a cut-off or damaged recording as a complete "
                                      "one with its metadata.yaml (as ros2 bag reindex)")
    p.add_argument("recording", help="a .mcap file or its run directory")
    p.add_argument("--out", help="the new run directory (default <run>_repaired beside it)")
    p.add_argument("--in-place", action="store_true",
                   help="replace the files, keeping each original as <file>.bak")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=cmd_repair)
    p = sub.add_parser("fatigue", help="fatigue of a recording with other fatigue settings, "
                                       "without re-running the model")
    p.add_argument("recording", help="a .mcap file or its run directory")
    p.add_argument("--sn-curve", help="DNV-RP-C203 S-N class (default: fatigue.sn_curve)")
    p.add_argument("--environment", help="air, seawater_cp or free_corrosion (default: "
                                         "fatigue.environment)")
    p.add_argument("--scf", type=float, help="stress concentration factor [-]")
    p.add_argument("--dff", type=float, help="design fatigue factor [-]")
    p.add_argument("--transient", type=float, help="start-up skipped [s] (default: config)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_fatigue)
    p = sub.add_parser("sweep", help="run a sweep file's load cases on Dask distributed: "
                                     "results table, long-term fatigue, plots")
    p.add_argument("sweep", type=Path, help="a sweep file (e.g. config/sweep.yaml)")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786",
                   help="an existing Dask scheduler (default: a LocalCluster here)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes, at most the "
                                               "machine's cores (default: all of them)")
    p.add_argument("--max-cases", type=int, default=MAX_CASES, metavar="N",
                   help=f"refuse a sweep of more cases (default {MAX_CASES})")
    p.add_argument("--out", type=Path, help="output directory (default sweeps/<sweep name>)")
    p.add_argument("--record", action="store_true",
                   help="write each case's MCAP recording under DIR/runs/")
    p.add_argument("--resume", action="store_true",
                   help="keep the cases DIR/cases.jsonl holds (keyed by a hash of their "
                        "full config) and run only the others")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--json", action="store_true", help="summary.json on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)
    return parser


#: Options whose value may start with "-" (a negative flow, offset or current component).
_SIGNED = ("--current", "--flow", "--vessel-offset")


def _join_signed(argv: Sequence[str]) -> list[str]:
    """``--flow -0.01@1`` as ``--flow=-0.01@1``: argparse takes a value that starts with "-"
    for an option unless it looks like a plain negative number."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        a = args[i]
        nxt = args[i + 1] if i + 1 < len(args) else ""
        if a in _SIGNED and nxt.startswith("-") and (nxt[1:2].isdigit() or nxt[1:2] == "."):
            out.append(f"{a}={args[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM (``signum``) stopped the command."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _ignore(signum: int, frame) -> None:
    """Further signals while a stopped command finishes (its recording) do nothing."""


#: A signal that came while ``_signals_deferred`` held it back (its number), or None.
_DEFERRED: dict[str, int | None] = {"held": None, "deferring": False}


def _interrupt(signum: int, frame) -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _ignore)
    if _DEFERRED["deferring"]:
        _DEFERRED["held"] = signum       # raised when the section ends
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def _signals_deferred():
    """A section a signal must not cut (the recording's directory made, its file not yet):
    SIGINT or SIGTERM during it is raised (Interrupted) as the section ends. (Blocking the
    signals in the main thread is not enough: a process-directed signal goes to any thread
    that does not block it, e.g. a BLAS thread, and Python then runs the handler in the main
    thread at its next bytecode check, inside the section.)"""
    _DEFERRED["deferring"] = True
    try:
        yield
    finally:
        _DEFERRED["deferring"] = False
        held, _DEFERRED["held"] = _DEFERRED["held"], None
    if held is not None:
        raise Interrupted(held)


def main(argv: Sequence[str] | None = None) -> int:
    import threading
    saved = {}
    if threading.current_thread() is threading.main_thread():
        saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        for sig, handler in saved.items():
            if handler is not signal.SIG_IGN:   # a background job of a shell stays immune
                signal.signal(sig, _interrupt)
    try:
        return _run(build_parser().parse_args(
            _join_signed(sys.argv[1:] if argv is None else argv)))
    except KeyboardInterrupt as exc:   # before the command began: nothing to finish
        return 128 + getattr(exc, "signum", signal.SIGINT)
    finally:
        for sig, handler in saved.items():   # (main() called in-process, e.g. by a test)
            signal.signal(sig, handler)


def _run(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except (ConfigError, ValueError, OSError) as exc:
        print(f"riser {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except NonFiniteStateError as exc:   # inputs that drive the model where it cannot follow
        print(f"riser {args.command}: error: {exc} (the inputs drive the model beyond what "
              "it represents; a step of the vessel offset wants top.ramp_time > 0)",
              file=sys.stderr)
        return 2
    except (MemoryError, OverflowError, RecursionError) as exc:   # a bound not foreseen
        print(f"riser {args.command}: error: {type(exc).__name__}: {exc} (the input asks for "
              "more than this machine can do)", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"\nriser {args.command}: interrupted", file=sys.stderr)
        return 128 + getattr(exc, "signum", signal.SIGINT)


if __name__ == "__main__":
    startup.exit_now(main())   # (Python's finalization skipped: nothing left for it)
