"""Soak: memory and disk of a long recorded run (prints figures; not a test).

    PYTHONPATH=. python bench/bench_soak.py [--hours 2] [--plain-writer --no-trim] [--no-record]
    PYTHONPATH=. python bench/bench_soak.py --node [--wall 600]     # riser_node over DDS

Runs the node's recording path offline, at realtime factor 0 (as fast as the solver goes): the
Simulator of the config (default: the package defaults, 100 elements, dt = 1 ms) stepped to
each 50 Hz publish tick and every tick recorded through the same RunRecorder call the node
makes (``write_outputs`` with the tick's /clock, SOURCE_NODE, log time = simulated time), plus
a current input once per simulated minute. No DDS (the node's publishers and /diagnostics are
not part of the recording path). Samples the process RSS (/proc/self/statm) once per simulated
minute, each time after the writer has drained its queue (at realtime factor 0 a backlog of up
to 4096 messages, ~10 MiB, would otherwise come and go in the samples), and prints:

- the RSS slope [MiB per simulated hour]: least squares over the samples after ``--warmup``
  simulated minutes (target below 0.5 MiB/h over 2 h simulated);
- disk use per simulated minute [MB] and the chunks written per simulated minute;
- what the writer's chunk index holds at the end [bytes per chunk], the growth that remains
  inherent in one unsplit file (``recording.max_file_size``/``max_duration`` bound it).

``--plain-writer --no-trim`` is the behaviour before the fix (mcap's own chunk-index list, no
heap trim; see riser_ros/recording/chunk_index.py and heap.py); ``--no-record`` runs without
recording (the baseline).

Measured (2 cores shared with other jobs, 2 h simulated, default config; RSS slopes are noisy,
+-0.2 MiB/h): before the fix 5.07, 5.40, 12.97 MiB/h; chunk-index store alone 1.17; store + heap
trim 0.47, 0.49, 0.57, 0.74 (median 0.53), of which 0.27 is the store (48 bytes x 99 chunks per
simulated minute); with --max-duration 1800 (5 files) 0.30; recording off 0.00. Disk 1.73 MB
per simulated minute. ``--node`` (riser_node over DDS, 3.1 h simulated at 15.6x): 0.81 MiB/h.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout
from riser_ros.model import Config, Riser, Simulator, load_config  # noqa: E402
from riser_ros.recording import recorder as recorder_module  # noqa: E402
from riser_ros.recording.chunk_index import ChunkIndexStore  # noqa: E402
from riser_ros.recording.run_recorder import SOURCE_NODE, RunRecorder  # noqa: E402

MIB = 1 << 20
REPO = Path(__file__).resolve().parent.parent


def rss_mib() -> float:
    """Resident set size of this process [MiB]."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / MIB


def slope_per_hour(minutes: np.ndarray, rss: np.ndarray) -> float:
    """Least-squares slope of RSS [MiB] over simulated time [min], in MiB per hour."""
    if minutes.size < 2:
        return float("nan")
    return float(np.polyfit(minutes, rss, 1)[0] * 60.0)


def chunk_index_cost(paths: list[Path]) -> tuple[int, float]:
    """(chunks in the files, bytes per chunk a ChunkIndexStore holds for them)."""
    chunks, nbytes = 0, 0
    for path in paths:
        with open(path, "rb") as f:
            store = ChunkIndexStore()
            for index in make_reader(f).get_summary().chunk_indexes:
                store.append(index)
        chunks += len(store)
        nbytes += store.nbytes()
    return chunks, nbytes / max(chunks, 1)


def run(args: argparse.Namespace) -> None:
    cfg = load_config(args.config) if args.config else Config()
    if args.plain_writer:
        recorder_module.install_chunk_index_store = lambda writer: False
    if args.no_trim:
        recorder_module.trim_heap = lambda: False
    sim = Simulator(cfg)
    z = Riser(cfg).z
    directory = Path(tempfile.mkdtemp(prefix="riser_soak_"))
    rec = None
    if not args.no_record:
        rec = RunRecorder(cfg, z, name="soak", directory=directory, source=SOURCE_NODE,
                          chunk_size=args.chunk_size,
                          max_file_size=args.max_file_size, max_duration=args.max_duration)
        rec.write_elevations(0)
    period = 1.0 / args.rate
    steps = max(1, int(round(period / sim.dt)))
    ticks_per_minute = int(round(60.0 / (steps * sim.dt)))
    minutes = int(round(args.hours * 60))
    samples_t, samples_rss = [], []
    wall0 = time.perf_counter()
    tick = 0
    try:
        for minute in range(minutes):
            if rec is not None:
                angle = np.deg2rad(10.0 * minute)
                speed = 0.5 + 0.1 * np.sin(minute)
                t_ns = int(round(sim.time * 1e9))
                rec.write_current(t_ns, speed * np.cos(angle), speed * np.sin(angle))
            for _ in range(ticks_per_minute):
                sim.step(steps)
                tick += 1
                if rec is not None:
                    t_ns = int(round(sim.time * 1e9))
                    rec.write_outputs(t_ns, sim.displacements, sim.bending_moments,
                                      sim.effective_tension, sim.wall_tension,
                                      sim_time_ns=t_ns)
            if rec is not None:   # sample with the writer caught up: no queue backlog
                deadline = time.monotonic() + 10.0
                while rec.status.queued and time.monotonic() < deadline:
                    time.sleep(0.001)
            samples_t.append(minute + 1)
            samples_rss.append(rss_mib())
            if args.verbose:
                print(f"  {minute + 1:5d} min simulated  RSS {samples_rss[-1]:8.2f} MiB  "
                      f"wall {time.perf_counter() - wall0:7.1f} s", flush=True)
    finally:
        status = None if rec is None else rec.close()
    wall = time.perf_counter() - wall0
    t = np.asarray(samples_t, float)
    r = np.asarray(samples_rss, float)
    after = t > args.warmup
    disk = sum(p.stat().st_size for p in directory.rglob("*.mcap"))
    print(f"bench_soak: {minutes} simulated minutes of {cfg.solver.n_elements} elements at "
          f"{args.rate:g} Hz ({tick} ticks), recording "
          f"{'off' if rec is None else 'on'}{' (plain mcap writer)' if args.plain_writer else ''}"
          f"{' (no heap trim)' if args.no_trim else ''}"
          f"{'' if rec is None else f', chunks of {args.chunk_size or cfg.recording.chunk_size} B'}"
          f", {wall:.0f} s wall ({minutes * 60 / wall:.1f}x real time)")
    print(f"  RSS: {r[0]:.2f} MiB after 1 min, {r[-1]:.2f} MiB at the end; slope after "
          f"{args.warmup:g} min warm-up: {slope_per_hour(t[after], r[after]):+.3f} MiB per "
          f"simulated hour ({int(after.sum())} samples)")
    if rec is not None and status is not None:
        files = rec.paths
        chunks, per_chunk = chunk_index_cost(files)
        per_hour = chunks / minutes * 60
        print(f"  disk: {disk / minutes / 1e6:.3f} MB per simulated minute "
              f"({disk / 1e6:.1f} MB in {len(files)} file{'s' if len(files) != 1 else ''}); "
              f"{chunks / minutes:.1f} chunks per simulated minute")
        print(f"  chunk index (inherent in one file): {per_chunk:.0f} bytes per chunk in the "
              f"store = {per_hour * per_chunk / MIB:.3f} MiB per simulated hour")
        print(f"  recorder: {status.message_count} messages, {status.dropped} dropped, "
              f"error {status.error}")
    shutil.rmtree(directory, ignore_errors=True)


def run_node(args: argparse.Namespace) -> None:
    """The node over DDS (riser_node at realtime_factor 0, recording on) for ``--wall``
    seconds: its RSS (/proc/<pid>/statm) against wall time, converted to simulated time with
    the simulated time the node reached (the last /clock it recorded)."""
    sys.path.insert(0, str(REPO / "test"))
    from ros_domain import new_domain  # a domain id no other process holds or uses
    from riser_ros.recording import read_recording, recording_files
    from riser_ros.recording.cdr import decode_clock
    directory = Path(tempfile.mkdtemp(prefix="riser_soak_node_"))
    env = dict(os.environ, ROS_DOMAIN_ID=str(new_domain()),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    cmd = [sys.executable, "-m", "riser_ros.ros.node", "--ros-args"]
    if args.config:
        cmd += ["--params-file", str(args.config)]
    params = {"node.realtime_factor": "0.0", "recording.enabled": "true",
              "recording.directory": str(directory),
              "recording.max_file_size": str(args.max_file_size),
              "recording.max_duration": str(float(args.max_duration))}
    for k, v in params.items():
        cmd += ["-p", f"{k}:={v}"]
    proc = subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    page = os.sysconf("SC_PAGE_SIZE")
    wall, rss = [], []
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < args.wall and proc.poll() is None:
            time.sleep(5.0)
            with open(f"/proc/{proc.pid}/statm") as f:
                rss.append(int(f.read().split()[1]) * page / MIB)
            wall.append(time.monotonic() - t0)
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(60)
    elapsed = time.monotonic() - t0
    runs = [d for d in directory.iterdir() if d.is_dir()]
    files = recording_files(runs[0])
    last = 0
    for message in read_recording(files[-1], topics=["/clock"], allow_incomplete=True):
        last = max(last, decode_clock(message.message))
    sim_min = last * 1e-9 / 60.0
    factor = sim_min * 60.0 / elapsed
    t_sim = np.asarray(wall) * factor / 60.0        # [simulated min]
    r = np.asarray(rss)
    after = t_sim > args.warmup
    disk = sum(p.stat().st_size for p in files)
    print(f"bench_soak --node: riser_node over DDS at realtime_factor 0, recording on, "
          f"{elapsed:.0f} s wall, {sim_min:.1f} simulated minutes ({factor:.1f}x real time), "
          f"exit code {code}")
    print(f"  RSS: {r[0]:.2f} MiB after 5 s, {r[-1]:.2f} MiB at the end; slope after "
          f"{args.warmup:g} simulated min: {slope_per_hour(t_sim[after], r[after]):+.3f} MiB per "
          f"simulated hour ({int(after.sum())} samples)")
    print(f"  disk: {disk / max(sim_min, 1e-9) / 1e6:.3f} MB per simulated minute "
          f"({len(files)} file{'s' if len(files) != 1 else ''})")
    shutil.rmtree(directory, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=2.0, help="simulated time [h]")
    parser.add_argument("--rate", type=float, default=50.0, help="publish/record rate [Hz]")
    parser.add_argument("--warmup", type=float, default=10.0,
                        help="simulated minutes left out of the slope [min]")
    parser.add_argument("--config", type=Path, help="ROS 2 parameter file (default: defaults)")
    parser.add_argument("--chunk-size", type=int, help="MCAP chunk size [bytes] (default: "
                        "the config's recording.chunk_size)")
    parser.add_argument("--no-trim", action="store_true",
                        help="the recorder does not trim the heap (before the fix)")
    parser.add_argument("--max-file-size", type=int, default=0, help="split size [bytes]")
    parser.add_argument("--max-duration", type=float, default=0.0, help="split duration [s]")
    parser.add_argument("--plain-writer", action="store_true",
                        help="mcap's own chunk index list (before the fix)")
    parser.add_argument("--no-record", action="store_true", help="recording off (baseline)")
    parser.add_argument("--verbose", action="store_true", help="print every RSS sample")
    parser.add_argument("--node", action="store_true",
                        help="run riser_node over DDS instead (needs ROS 2; see --wall)")
    parser.add_argument("--wall", type=float, default=600.0,
                        help="--node: wall-clock length of the run [s]")
    args = parser.parse_args()
    if args.hours <= 0 or args.rate <= 0:
        raise SystemExit("bench_soak: --hours and --rate must be positive")
    if args.node:
        run_node(args)
    else:
        run(args)


if __name__ == "__main__":
    main()
