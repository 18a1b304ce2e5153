"""The NDP riser validation (``make docs``): runs config/ndp_validation.yaml on Dask and writes
docs/viv_validation.md with its figures against the measurements of docs/data/.

    python docs/viv_validation.py [--workers 2] [--out DIR]

Each case is one tow speed, one coefficient set (generic, ulveseter2019) and one drag
amplification (none, chaplin) of the synchronisation model on config/ndp_riser.yaml; its VIV
response metrics (riser_ros.analysis.viv_response) are compared with Trim et al. (2005) and
Thorsen et al. (2016) (docs/data/ndp_riser_trim2005*.csv). The package is imported from this
checkout. Figures: docs/viv_validation_sigma.png, _frequency.png, _strain.png.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SWEEP = ROOT / "config" / "ndp_validation.yaml"
#: The measured mean f D / U at the five speeds of Trim et al. Fig. 18 [-] is computed from
#: docs/data/ndp_riser_trim2005_frequencies.csv; the issue's targets with ulveseter2019:
TARGETS = {"strain_log_error": 0.18, "strouhal_rel": 0.05, "sigma_rel": 0.10}
#: What CableDyn reached with the same sets (its published NDP validation), for scale.
CABLEDYN = {"ulveseter2019": (0.178, 0.145), "generic": (0.277, 0.19)}


def read_csv(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def run(workers: int, out: Path) -> list[tuple[dict, dict]]:
    """(case overrides, result) of every case of the sweep, in case order."""
    from riser_ros.sweep.engine import run_sweep
    from riser_ros.sweep.spec import load_sweep
    sweep = load_sweep(SWEEP)
    done = run_sweep(sweep, out, workers=workers, progress=True)
    return [(case.overrides, res) for case, res in zip(sweep.cases, done.results)]


def group(rows) -> dict[tuple[str, str], list[tuple[float, dict]]]:
    out: dict = {}
    for over, res in rows:
        if res["status"] != "ok":
            raise RuntimeError(f"case {over} failed: {res['error']}")
        key = (over["viv.coefficients"], over["viv.drag_amplification"])
        out.setdefault(key, []).append((float(over["current.speed"]), res))
    return {k: sorted(v, key=lambda t: t[0]) for k, v in out.items()}


def metrics(cases, measured, freqs) -> dict:
    """The comparison of one set: per speed arrays and the summary figures."""
    u = np.array([s for s, _ in cases])
    v = [r["viv_response"] for _, r in cases]

    def col(name):
        return np.array([np.nan if x[name] is None else x[name] for x in v], float)
    meas = {float(r["speed_ms"]): r for r in measured}
    strain = col("crossflow_fundamental_strain") / 1e-4
    m_strain = np.array([float(meas[s]["cf_strain_1e4"]) for s in u])
    cf, il = col("crossflow_sigma_over_d"), col("inline_sigma_over_d")
    m_cf = np.array([float(meas[s]["cf_sigma_over_d"]) for s in u])
    m_il = np.array([float(meas[s]["il_sigma_over_d"]) for s in u])
    st_cf, st_il = col("crossflow_strouhal"), col("inline_strouhal")
    fmeas = {float(r["speed_ms"]): r for r in freqs}
    at = [i for i, s in enumerate(u) if s in fmeas]
    m_st = np.array([float(fmeas[u[i]]["cf_frequency_hz"]) * 0.027 / u[i] for i in at])
    tension = np.array([r["mean_top_tension_N"] for _, r in cases])
    return {"speed": u, "strain": strain, "m_strain": m_strain, "cf": cf, "il": il,
            "m_cf": m_cf, "m_il": m_il, "st_cf": st_cf, "st_il": st_il, "at": at,
            "m_st": m_st, "tension": tension,
            "cf_raw": col("crossflow_sigma_over_d_raw"), "il_raw": col("inline_sigma_over_d_raw"),
            "strain_log_error": float(np.sqrt(np.mean(np.log(strain / m_strain) ** 2))),
            "strouhal_mean": float(np.mean(st_cf[at])), "measured_strouhal": float(m_st.mean()),
            "cf_mean": float(np.mean(cf)), "il_mean": float(np.mean(il)),
            "m_cf_mean": float(np.mean(m_cf)), "m_il_mean": float(np.mean(m_il))}


def plots(results: dict, out: Path) -> list[str]:
    os.environ.setdefault("MPLCONFIGDIR", str(out / "matplotlib"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    styles = {("generic", "none"): "s-", ("ulveseter2019", "none"): "o-",
              ("generic", "chaplin"): "s:", ("ulveseter2019", "chaplin"): "o:"}
    any_m = next(iter(results.values()))
    names = []
    for name, panels in (
            ("sigma", [("cf", "m_cf", "CF sigma/D [-]"), ("il", "m_il", "IL sigma/D [-]")]),
            ("frequency", [("st_cf", None, "CF f D/U [-]"), ("st_il", None, "IL f D/U [-]")]),
            ("strain", [("strain", "m_strain", "fundamental CF strain [1e-4]")])):
        fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4), squeeze=False)
        for ax, (key, mkey, label) in zip(axes[0], panels):
            for group_key, m in results.items():
                ax.plot(m["speed"], m[key], styles.get(group_key, ".-"), ms=3,
                        label=f"{group_key[0]}, drag amp. {group_key[1]}")
            if mkey:
                ax.plot(any_m["speed"], any_m[mkey], "k^", ms=5, label="measured")
            elif key == "st_cf":
                ax.plot(any_m["speed"][any_m["at"]], any_m["m_st"], "k^", ms=5,
                        label="measured (Trim Fig. 18)")
            elif key == "st_il":
                ax.plot(any_m["speed"][any_m["at"]], 2 * any_m["m_st"], "k^", ms=5,
                        label="2 x measured CF")
            ax.set_xlabel("tow speed U [m/s]")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("NDP high-mode riser (Trim et al. 2005): synchronisation model")
        fig.tight_layout()
        path = DOCS / f"viv_validation_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        names.append(path.name)
    return names


def markdown(results: dict, figures: list[str]) -> str:
    lines = ["# VIV validation: the NDP high-mode riser", "",
             "Generated by `python docs/viv_validation.py` (part of `make docs`) from "
             "`riser sweep config/ndp_validation.yaml`: the towed riser of "
             "`config/ndp_riser.yaml` (38 m, D 27 mm, EI 598.8 N m^2, 0.933 kg/m, fresh "
             "water, 4 kN in still water through a 3.5 kN/m spring, no gravity along the axis, "
             "200 elements, dt 0.25 ms, 30 s per speed of which the first 10 s are skipped) at "
             "the 22 tow speeds of Trim et al. (2005), against their measurements "
             "(`docs/data/`, CableDyn's digitisations). Metric definitions: "
             "`riser_ros/analysis/viv_response.py` (sigma/D band-passed to 0.5-1.5 x its "
             "dominant frequency and averaged over the nodes; the fundamental CF strain the "
             "largest RMS along the riser of kappa D / 2 band-passed the same way; f D / U from "
             "the curvature spectra).", "",
             "`generic` is blind to these tests; `ulveseter2019` was fitted to them, so its "
             "comparison checks the implementation. Each set runs without and with Chaplin's "
             "drag amplification of the in-line drag.", "",
             "## Summary", "",
             "| set | drag amplification | strain r.m.s. log error | mean CF f D/U (5 speeds) "
             "| mean CF sigma/D | mean IL sigma/D | mean top tension [N] |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    first = next(iter(results.values()))
    for (cset, amp), m in results.items():
        lines.append(
            f"| {cset} | {amp} | {m['strain_log_error']:.3f} | {m['strouhal_mean']:.4f} "
            f"({m['strouhal_mean'] / m['measured_strouhal'] - 1:+.1%}) | {m['cf_mean']:.3f} "
            f"({m['cf_mean'] / m['m_cf_mean'] - 1:+.1%}) | {m['il_mean']:.3f} "
            f"({m['il_mean'] / m['m_il_mean'] - 1:+.1%}) | {m['tension'].min():.0f} - "
            f"{m['tension'].max():.0f} |")
    lines += [f"| measured | | | {first['measured_strouhal']:.4f} | {first['m_cf_mean']:.3f} | "
              f"{first['m_il_mean']:.3f} | 4067 - 6285 (Ulveseter et al. 2019) |", ""]
    uls = results.get(("ulveseter2019", "none"))
    if uls:
        ok = [uls["strain_log_error"] <= TARGETS["strain_log_error"],
              abs(uls["strouhal_mean"] / uls["measured_strouhal"] - 1) <= TARGETS["strouhal_rel"],
              abs(uls["cf_mean"] / uls["m_cf_mean"] - 1) <= TARGETS["sigma_rel"],
              abs(uls["il_mean"] / uls["m_il_mean"] - 1) <= TARGETS["sigma_rel"]]
        lines += ["Targets with `ulveseter2019` (and no drag amplification, the default): "
                  f"strain r.m.s. log error <= 0.18: {uls['strain_log_error']:.3f} "
                  f"({'met' if ok[0] else 'missed'}); mean CF f D/U within 5 % of "
                  f"{uls['measured_strouhal']:.3f}: {uls['strouhal_mean']:.4f} "
                  f"({'met' if ok[1] else 'missed'}); mean CF and IL sigma/D within 10 %: "
                  f"{uls['cf_mean'] / uls['m_cf_mean'] - 1:+.1%}, "
                  f"{uls['il_mean'] / uls['m_il_mean'] - 1:+.1%} "
                  f"({'met' if ok[2] and ok[3] else 'missed'}). CableDyn's figures with the "
                  "same sets: ulveseter2019 0.178 and f D/U 0.145; generic 0.277 and 0.19.", ""]
    lines += ["## Per speed", ""]
    for (cset, amp), m in results.items():
        lines += [f"### {cset}, drag amplification {amp}", "",
                  "| U [m/s] | CF sigma/D (meas.) | IL sigma/D (meas.) | CF f D/U | IL f D/U | "
                  "strain [1e-4] (meas.) | raw CF / IL sigma/D | top tension [N] |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for i, u in enumerate(m["speed"]):
            lines.append(
                f"| {u:.1f} | {m['cf'][i]:.3f} ({m['m_cf'][i]:.3f}) | {m['il'][i]:.3f} "
                f"({m['m_il'][i]:.3f}) | {m['st_cf'][i]:.3f} | {m['st_il'][i]:.3f} | "
                f"{m['strain'][i]:.3f} ({m['m_strain'][i]:.3f}) | {m['cf_raw'][i]:.3f} / "
                f"{m['il_raw'][i]:.3f} | {m['tension'][i]:.0f} |")
        lines.append("")
    lines += ["## Figures", ""] + [f"![{f}]({f})" for f in figures] + [""]
    lines += ["## Reading it", "",
              "- The response frequency: `ulveseter2019` (f_0 0.144) follows the measured "
              "f D/U of about 0.143 across the speeds; `generic` (f_0 0.18) responds near "
              "0.19, like the rigid-cylinder Strouhal number, not like this riser.",
              "- Drag amplification: Chaplin's factor (1 + 2.3 s + 1.7 s^2 on the in-line "
              "drag) on top of the in-line VIV force raises the mean drag, the bow and, "
              "through the spring, the tension far beyond the 4067 - 6285 N measured; it also "
              "moves the cross-flow amplitude away from the measurements. The default is "
              "therefore `none`; the in-line VIV force carries the in-line response.",
              "- The raw sigma/D columns keep slow swings of the whole line (below 0.5 x the "
              "dominant frequency): the band-passed values are the VIV response the "
              "measurements (from strain gauges) describe.", ""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="sweep directory (default: temp)")
    a = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory(prefix="riser_ndp_") as tmp:
        out = a.out or Path(tmp)
        rows = run(a.workers, out)
        measured = read_csv(DOCS / "data" / "ndp_riser_trim2005.csv")
        freqs = read_csv(DOCS / "data" / "ndp_riser_trim2005_frequencies.csv")
        results = {k: metrics(v, measured, freqs) for k, v in sorted(group(rows).items())}
        figures = plots(results, Path(tmp))
    (DOCS / "viv_validation.md").write_text(markdown(results, figures))
    print("wrote docs/viv_validation.md and", ", ".join(f"docs/{f}" for f in figures))
    for k, m in results.items():
        print(f"  {k}: strain log error {m['strain_log_error']:.3f}, f D/U "
              f"{m['strouhal_mean']:.4f}, sigma/D CF {m['cf_mean']:.3f} IL {m['il_mean']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
