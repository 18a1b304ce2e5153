"""The blind prediction of the Delta Flume VIV trial (Chaplin et al. 2005a, b): runs
config/delta_flume_blind.yaml and writes docs/viv_blind_prediction.md and .csv.

    python docs/viv_blind_prediction.py [--workers 2]           # run the nine cases
    python docs/viv_blind_prediction.py --still-water-tensions  # print the T_0 of the cases

The nine cases' inputs (speed, mean top tension measured in the run) are those of the trial;
the riser is config/riser.yaml as it is (the default: the synchronisation model with the
ulveseter2019 set, no drag amplification, the 11.4 kN/m tensioning spring). The measured
responses are not used anywhere: the comparison follows once the prediction is committed.

The top tension of each case: the spring raises the top tension as the riser bows, so the
case's still-water tension T_0 (riser.top_tension in the sweep file) is the one whose static
state under the case's current has the measured mean top tension: T_0 = T_m - k_s dL(T_m),
dL the geometric shortening of the static state at the tension T_m (exact: the static fixed
point T = T_0 + k_s dL(T) then returns T_m). ``--still-water-tensions`` prints them from the
measured means listed here (CASES), for the sweep file.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SWEEP = ROOT / "config" / "delta_flume_blind.yaml"
#: The trial's inputs (VIV_VALIDATION §3 of the team's brief; Chaplin et al. 2005a): case,
#: speed [m/s], mean top tension measured in the run [N], its standard deviation [N].
CASES = [(1, 0.16, 405.0, 2.0), (2, 0.21, 407.0, 3.0), (3, 0.31, 457.0, 3.0),
         (4, 0.40, 506.0, 8.0), (5, 0.54, 598.0, 15.0), (6, 0.60, 670.0, 14.0),
         (7, 0.70, 743.0, 8.0), (8, 0.85, 923.0, 14.0), (9, 0.95, 1002.0, 65.0)]
#: The prediction's columns: (name, VivResponse key, scale, format).
COLUMNS = [("dominant CF mode", "crossflow_mode", 1, "{:d}"),
           ("CF frequency [Hz]", "crossflow_mode_frequency_hz", 1, "{:.2f}"),
           ("max half peak-to-peak CF / D", "crossflow_half_peak_to_peak_over_d", 1, "{:.3f}"),
           ("max mean IL / D", "inline_mean_over_d", 1, "{:.2f}"),
           ("max dynamic IL amplitude / D", "inline_dynamic_amplitude_over_d", 1, "{:.3f}"),
           ("std curvature x D, IL [1e-3]", "inline_curvature_std_times_d", 1e3, "{:.3f}"),
           ("std curvature x D, CF [1e-3]", "crossflow_curvature_std_times_d", 1e3, "{:.3f}"),
           ("mean top tension [N]", "top_tension_mean_n", 1, "{:.0f}"),
           ("std top tension [N]", "top_tension_std_n", 1, "{:.1f}")]


def still_water_tension(speed: float, tension: float) -> float:
    """T_0 [N] whose static state at ``speed`` [m/s] has the top tension ``tension`` [N]."""
    from riser_ros.model import Riser, load_config
    from riser_ros.model.structure.statics import geometric_shortening, series_stiffness
    cfg = load_config(ROOT / "config" / "riser.yaml", [f"current.speed={speed}"])
    rigid = Riser(cfg.replace(**{"riser.top_spring": 0.0}))
    st = rigid.static_state(top_tension=tension)
    return tension - series_stiffness(Riser(cfg)) * geometric_shortening(rigid, st.transverse)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--still-water-tensions", action="store_true")
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    if a.still_water_tensions:
        for case, speed, tension, _ in CASES:
            print(f"case {case}: U {speed} m/s, T_m {tension:g} N -> riser.top_tension "
                  f"{still_water_tension(speed, tension):.1f}")
        return 0
    from riser_ros.sweep.engine import run_sweep
    from riser_ros.sweep.spec import load_sweep
    sweep = load_sweep(SWEEP)
    with tempfile.TemporaryDirectory(prefix="riser_blind_") as tmp:
        done = run_sweep(sweep, Path(tmp), workers=a.workers, progress=True)
    rows = []
    for (case, speed, tension, std), res, cfg in zip(CASES, done.results, done.configs):
        if res["status"] != "ok":
            raise RuntimeError(f"case {case} failed: {res['error']}")
        v = res["viv_response"]
        row = {"case": case, "speed_ms": speed, "input_mean_top_tension_n": tension,
               "still_water_tension_n": cfg["riser"]["top_tension"]}
        for name, key, scale, _ in COLUMNS:
            row[key] = None if v[key] is None else v[key] * scale
        rows.append(row)
    with (DOCS / "viv_blind_prediction.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    head = "| case | U [m/s] | " + " | ".join(n for n, *_ in COLUMNS) + " |"
    table = [head, "|" + " --- |" * (2 + len(COLUMNS))]
    for r in rows:
        cells = [("-" if r[key] is None else fmt.format(int(r[key]) if fmt == "{:d}" else
                                                         r[key]))
                 for _, key, _, fmt in COLUMNS]
        table.append(f"| {r['case']} | {r['speed_ms']:.2f} | " + " | ".join(cells) + " |")
    text = (DOCS / "viv_blind_prediction.md").read_text()
    start, end = "<!-- prediction:begin -->", "<!-- prediction:end -->"
    i, j = text.index(start) + len(start), text.index(end)
    (DOCS / "viv_blind_prediction.md").write_text(text[:i] + "\n" + "\n".join(table) + "\n"
                                                  + text[j:])
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
