"""SHA-256 of the model's outputs on a fixed input history: a refactoring that must not change
a bit (e.g. issue 22's move of riser_ros/model into subpackages) leaves every hash as it was.

Cases: config/riser.yaml (VIV on: the synchronisation model, the top spring), the same with
viv.enabled=false and riser.top_spring=0.0, and the Facchinetti wake oscillator; each with
solver.kernel compiled and numpy. Each case runs 4 s of simulated time through every input
path of the Simulator's public API (current ramps and steps, a K x 3 profile, a flow ramp, a
top tension, the coefficients, a top offset ramp, a tension variation) and hashes, every
0.05 s, the displacements (n, 3) [m], bending moments (n, 2) [N m], effective and wall tension
(n,) [N], stress (n,) [Pa] and the VIV views. Then ``riser sim config/riser.yaml --duration 5
--json`` records a run, and its message payloads (per topic, log time and CDR bytes, in file
order) and the JSON statistics are hashed.

The hashes depend on the machine (BLAS, the CPU's vector units, Numba's code), not only on the
sources: compare two commits on one machine. ``--save FILE`` writes them, ``--check FILE``
compares with a saved run and exits 1 on any difference.

    python bench/bit_identity.py --save /tmp/before.json     # on the commit before
    python bench/bit_identity.py --check /tmp/before.json    # after the change
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "riser.yaml"

#: The cases: name -> overrides of config/riser.yaml.
CASES = {
    "viv_sync": [],
    "viv_off": ["viv.enabled=false", "riser.top_spring=0.0"],
    "viv_facchinetti": ["viv.model=facchinetti", "riser.top_spring=0.0"],
}
KERNELS = ("compiled", "numpy")
#: Output sample interval [s] and simulated time per case [s].
SAMPLE = 0.05
DURATION = 4.0


def _outputs(sim) -> list[np.ndarray]:
    return [sim.displacements, sim.bending_moments, sim.effective_tension, sim.wall_tension,
            sim.stress, sim.wake_variable, sim.lift_force, sim.rms_a_over_d,
            np.array([sim.time, sim.present_top_tension, sim.flow_rate])]


def _update(h: "hashlib._Hash", arrays: list[np.ndarray]) -> None:
    for a in arrays:
        a = np.ascontiguousarray(a, dtype="<f8")
        h.update(str(a.shape).encode())
        h.update(a.tobytes())


def _schedule(sim) -> dict[float, object]:
    """Input changes at simulated times [s]: every setter and both ramp kinds."""
    return {
        0.5: lambda: sim.set_current_speed(0.6, 10.0, ramp_time=0.4),
        1.2: lambda: sim.set_flow_rate(1e-4, ramp_time=0.3),
        1.7: lambda: sim.set_top_tension(1100.0),
        # a synchronisation set is fitted at its C_D: there C_a only
        2.0: lambda: sim.set_coefficients(
            drag_coefficient=None if sim.config.viv.enabled
            and sim.config.viv.model == "synchronisation" else 1.1,
            added_mass_coefficient=0.9),
        2.3: lambda: sim.set_top_offset(0.02, 0.01, ramp_time=0.3),
        2.8: lambda: sim.set_current([[0.0, 0.3, 0.0], [6.0, 0.7, 0.1], [13.12, 0.0, 0.0]],
                                     ramp_time=0.2),
        3.3: lambda: sim.set_tension_variation(40.0, 0.8),
        3.6: lambda: sim.set_current_speed(0.4),
    }


def run_case(overrides: list[str], kernel: str) -> str:
    """The hex SHA-256 of one case's outputs."""
    from riser_ros.model import Simulator, load_config
    cfg = load_config(CONFIG, overrides=[*overrides, f"solver.kernel={kernel}"])
    sim = Simulator(cfg, kernel_compile="wait")
    assert sim.kernel == kernel, (sim.kernel, kernel)
    changes = _schedule(sim)
    h = hashlib.sha256()
    per = int(round(SAMPLE / sim.dt))
    t_next = sorted(changes)
    for k in range(int(round(DURATION / SAMPLE))):
        t = k * SAMPLE
        for tc in [tc for tc in t_next if tc <= t + 1e-9]:
            changes[tc]()
            t_next.remove(tc)
        sim.step(per)
        _update(h, _outputs(sim))
    return h.hexdigest()


def run_recording() -> dict[str, str]:
    """``riser sim --duration 5 --json``: hashes of its recording's messages, per topic, and
    of its statistics."""
    from mcap.reader import make_reader
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "riser_ros.cli", "sim", str(CONFIG), "--duration", "5",
               "--json", "--quiet", "--name", "bit_identity", "--directory", tmp]
        res = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp,
                             env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        if res.returncode != 0:
            raise SystemExit(f"riser sim failed:\n{res.stderr}")
        summary = json.loads(res.stdout)
        files = sorted(Path(tmp, "bit_identity").glob("*.mcap"))
        topics: dict[str, hashlib._Hash] = {}
        for f in files:
            with f.open("rb") as fh:
                for _schema, channel, msg in make_reader(fh).iter_messages(log_time_order=False):
                    h = topics.setdefault(channel.topic, hashlib.sha256())
                    h.update(msg.log_time.to_bytes(8, "little") + msg.data)
    out = {f"recording {t}": h.hexdigest() for t, h in sorted(topics.items())}
    keep = {k: summary[k] for k in ("steps", "duration_s", "max_displacement_m",
                                    "max_rms_a_over_d", "dominant_frequency_hz",
                                    "dominant_mode") if k in summary}
    out["sim --json statistics"] = hashlib.sha256(
        json.dumps(keep, sort_keys=True).encode()).hexdigest()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--save", type=Path, help="write the hashes to this JSON file")
    ap.add_argument("--check", type=Path, help="compare with the hashes in this JSON file")
    args = ap.parse_args(argv)
    hashes: dict[str, str] = {}
    for name, overrides in CASES.items():
        for kernel in KERNELS:
            hashes[f"{name} {kernel}"] = run_case(overrides, kernel)
            print(f"{name:16s} {kernel:9s} {hashes[f'{name} {kernel}']}", flush=True)
    for key, value in run_recording().items():
        hashes[key] = value
        print(f"{key:26s} {value}", flush=True)
    if args.save:
        args.save.write_text(json.dumps(hashes, indent=1, sort_keys=True) + "\n")
    if args.check:
        ref = json.loads(args.check.read_text())
        diff = sorted(k for k in set(ref) | set(hashes) if ref.get(k) != hashes.get(k))
        print("identical" if not diff else f"DIFFERENT: {', '.join(diff)}")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
