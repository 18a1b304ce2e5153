"""VIV fatigue life of the Delta Flume riser at three current speeds (prints a Markdown table).

    python docs/fatigue_table.py [--duration 300] [--transient 60] [--speeds 0.3 0.6 0.9]

Each speed is an offline run of config/riser.yaml as it is (100 elements, the lower 45 % of the
length in the current, 1000 N in still water through the 11.4 kN/m spring, the synchronisation
model with its default set) at ``--dt`` (default 0.5 ms, below 1/200 of the nominal shedding
period at 0.9 m/s), recorded and analysed as
``riser fatigue`` does: F1 in seawater with cathodic protection, SCF 1, DFF 1, the 8 hot spots
round the 16 mm structural tube, rainflow over the samples after ``--transient``. The table is
in docs/physics.md §11.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from riser_ros.analysis import load_dataset  # noqa: E402
from riser_ros.analysis.fatigue import fatigue_of  # noqa: E402
from riser_ros.model import load_config  # noqa: E402
from riser_ros.model.runs.run import run_simulation, summarise  # noqa: E402
from riser_ros.recording.run_recorder import RunArrays, record_arrays  # noqa: E402


def life_at(speed: float, duration: float, transient: float, dt: float,
            directory: Path) -> dict:
    """One speed [m/s]: the run's VIV summary and the fatigue of its recording."""
    cfg = load_config(REPO / "config" / "riser.yaml", overrides=[
        "viv.enabled=true", f"current.speed={speed}", f"analysis.transient={transient}",
        f"solver.dt={dt}",
        "fatigue.sn_curve=F1", "fatigue.environment=seawater_cp", "fatigue.scf=1.0",
        "fatigue.dff=1.0"])
    t0 = time.perf_counter()
    res = run_simulation(cfg, duration, live_fatigue=False)
    s = summarise(cfg, res)
    path = record_arrays(RunArrays(res.time, res.displacement, res.elevation,
                                   res.bending_moment, res.tension), cfg,
                         f"delta_flume_{speed:.1f}", directory)
    fat = fatigue_of(load_dataset(path, progress=False))
    w = fat.as_dict()["worst"]
    n = fat.worst_node
    return {"speed": speed, "a_over_d": s["max_rms_a_over_d"]["crossflow"],
            "mode": s["dominant_mode"]["crossflow"], "freq": s["dominant_frequency_hz"]["crossflow"],
            "z": w["elevation_m"], "angle": w["hot_spot_angle_deg"],
            "max_range_mpa": float(fat.worst_ranges.max()) / 1e6 if fat.worst_ranges.size else 0.0,
            "rate": w["damage_rate_per_year"], "life_years": w["life_years"],
            "life_hours": w["life_years"] * 365.25 * 24.0,
            "median_life_years": float(np.median(fat.life_years[1:-1])),
            "node": n, "wall_s": time.perf_counter() - t0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated time [s]")
    ap.add_argument("--transient", type=float, default=60.0, help="skipped start-up [s]")
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.3, 0.6, 0.9])
    ap.add_argument("--dt", type=float, default=0.0005,
                    help="time step [s] (below 1/200 of the shedding period at 0.9 m/s)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [life_at(u, args.duration, args.transient, args.dt, Path(tmp))
                for u in args.speeds]
    print(f"Delta Flume riser, VIV on, {args.duration:g} s per speed ({args.transient:g} s "
          f"skipped), dt = {args.dt:g} s; F1 seawater with CP, SCF 1, DFF 1")
    print()
    print("| current [m/s] | CF RMS A/D | CF mode (freq. [Hz]) | worst node z [m] | hot spot "
          "[deg] | largest range [MPa] | damage rate [1/year] | life [year] | life [h] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['speed']:.1f} | {r['a_over_d']:.3f} | {r['mode']} ({r['freq']:.2f}) | "
              f"{r['z']:.2f} | {r['angle']:.0f} | {r['max_range_mpa']:.1f} | {r['rate']:.3g} | "
              f"{r['life_years']:.3g} | {r['life_hours']:.3g} |")
    print()
    print("wall time per speed [s]: " + ", ".join(f"{r['wall_s']:.0f}" for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
