"""Issue 20, defect 9: the offline tools' configuration, attacked and fumbled.

Each probe of the issue, as the command runs it (a subprocess with its address space capped
at 3 GiB and a time bound): a clear one-line error and exit 2, never a traceback, a hang or
gigabytes of memory; ``--flow -0.01@1`` is accepted. Then a seeded config fuzzer (probe
class 4 of the issue, in small form): mutations of config/riser.yaml through ``riser static``
in this process, each under a time bound, with the growth of the peak memory bounded.
"""

from __future__ import annotations

import random
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from riser_ros.cli import main
from riser_ros.model.config import load_config
from time_bound import time_bound

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
#: Time bound of one command [s] (a clean refusal takes 1 to 3 s here, mostly imports).
BOUND_S = 60
#: Address space of one command [bytes]: numpy, scipy and numba need about 1 GiB of it.
ADDRESS_SPACE = 3 << 30


def riser(*argv: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """`riser ARGV` in a process capped at ADDRESS_SPACE bytes and BOUND_S seconds."""
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    return subprocess.run([sys.executable, "-m", "riser_ros.cli", *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=BOUND_S, preexec_fn=cap)


def one_line_error(res: subprocess.CompletedProcess, needle: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert "Traceback" not in res.stderr, res.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("riser ") and needle in lines[0], lines


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("configs")
    out = {"deep": d / "deep.yaml", "bomb": d / "bomb.yaml", "scenario": d / "bad_sc.yaml",
           "string": d / "string.yaml", "empty": d / "empty.yaml", "sweep": d / "sweep.yaml",
           "small_sweep": d / "small_sweep.yaml"}
    out["deep"].write_text("[" * 100_000 + "]" * 100_000)
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for k in range(1, 9):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]")
    lines.append("riser_node: {ros__parameters: {current: {profile: *a8}}}")
    out["bomb"].write_text("\n".join(lines) + "\n")             # 10^9 nodes once expanded
    out["scenario"].write_text("rate: [10\ncurrent: {0.0: [0.5\n")
    out["string"].write_text("riser_node:\n  ros__parameters:\n    solver:\n"
                             "      n_elements: '100'\n")
    out["empty"].write_text("# nothing but a comment\n")
    speeds = ", ".join(f"{0.001 * i:g}" for i in range(1000))
    tensions = ", ".join(f"{900.0 + i:g}" for i in range(1000))
    out["sweep"].write_text(f"base: {CONFIG}\nduration: 1.0\nproduct: {{current.speed: "
                            f"[{speeds}], riser.top_tension: [{tensions}]}}\n")
    out["small_sweep"].write_text(f"base: {CONFIG}\nduration: 1.0\n"
                                  "product: {current.speed: [0.1, 0.2]}\n")
    return out


PROBES = [
    ("dt 1e-300", lambda f: ["sim", str(CONFIG), "--set", "solver.dt=1e-300"], "solver.dt"),
    ("duration 1e12", lambda f: ["sim", str(CONFIG), "--duration", "1e12"], "--max-steps"),
    ("dt 1e-9", lambda f: ["sim", str(CONFIG), "--set", "solver.dt=1e-9"], "solver.dt"),
    ("dt 1e-6 for 60 s", lambda f: ["sim", str(CONFIG), "--set", "solver.dt=1e-6"],
     "--max-steps"),
    ("samples of 27 GiB", lambda f: ["sim", str(CONFIG), "--duration", "3600",
                                     "--sample-rate", "1000"], "--max-memory"),
    ("/dev/zero", lambda f: ["sim", "/dev/zero"], "larger than"),
    ("nested 100k deep", lambda f: ["sim", str(f["deep"])], "nest"),
    ("alias bomb", lambda f: ["sim", str(f["bomb"])], "aliases"),
    ("malformed scenario", lambda f: ["sim", str(CONFIG), "--scenario", str(f["scenario"])],
     "not valid YAML"),
    ("n_elements '100'", lambda f: ["sim", str(f["string"])], "must be an integer"),
    ("empty config", lambda f: ["sim", str(f["empty"])], "empty parameter file"),
    ("10^6 cases", lambda f: ["sweep", str(f["sweep"])], "--max-cases"),
    ("1000 workers", lambda f: ["sweep", str(f["small_sweep"]), "--workers", "1000"],
     "--workers"),
]


@pytest.mark.parametrize("label, argv, needle", PROBES, ids=[p[0] for p in PROBES])
def test_each_probe_of_the_issue_is_one_line_and_exit_2(files, label, argv, needle):
    t0 = time.monotonic()
    one_line_error(riser(*argv(files), "--quiet"), needle)
    assert time.monotonic() - t0 < BOUND_S


def test_a_negative_flow_or_offset_event_is_accepted(capsys):
    """argparse took ``-0.01@1`` for an option; the events now take signed values."""
    rc = main(["sim", str(CONFIG), "--set", "solver.n_elements=20", "--duration", "2",
               "--flow", "-0.0001@1", "--vessel-offset", "-0.01,0.005@0.5", "--current",
               "0.5,-30@0.2", "--no-record", "--quiet", "--json"])
    assert rc == 0, capsys.readouterr().err
    steps = round(2.0 / load_config(CONFIG).solver.dt)
    assert f'"steps": {steps}' in capsys.readouterr().out


def test_a_plain_exponent_is_a_number_and_a_quoted_one_is_text(tmp_path, capsys):
    """YAML 1.2 (and ROS 2) read a plain 1e3 as a float; a quoted '1000.0' is a string and
    refused where a number is expected, as ROS refuses it for a double parameter."""
    plain = tmp_path / "plain.yaml"
    plain.write_text("riser_node:\n  ros__parameters:\n    riser:\n      top_tension: 1.2e3\n"
                     "      length: 13.12\n    solver:\n      n_elements: 20\n"
                     "      dt: 2e-3\n")
    assert main(["static", str(plain), "--json"]) == 0
    capsys.readouterr()
    quoted = tmp_path / "quoted.yaml"
    quoted.write_text(plain.read_text().replace("1.2e3", "'1.2e3'"))
    assert main(["static", str(quoted)]) == 2
    assert "must be a number" in capsys.readouterr().err


def _mutate(data: dict, rng: random.Random) -> object:
    """One seeded mutation of the parsed parameter file (a deep copy)."""
    params = data["riser_node"]["ros__parameters"]
    section = rng.choice(sorted(params))
    key = rng.choice(sorted(params[section]))
    wrong = [str(params[section][key]), [1, 2, 3], {"x": 1}, None, True, -1e308, 1e308,
             float("nan"), float("inf"), 10**30, "", "a" * 10_000, [[[[1]]]],
             list(range(3 * 2000)), 0, -1]
    kind = rng.randrange(6)
    if kind == 0:
        params[section][key] = rng.choice(wrong)
    elif kind == 1:
        del params[section][key]
    elif kind == 2:
        params[section][key + "x"] = 1.0                         # an unknown key
    elif kind == 3:
        params[rng.choice(["riser", "solver", "nonsense"])] = rng.choice(wrong)
    elif kind == 4:
        return {"riser_node": rng.choice(wrong)}
    else:
        params[section][key] = rng.choice(wrong)
        params["solver"] = {"n_elements": rng.choice([2, 5000, 5001, 0]), "dt": 1e-6}
    return data


def test_config_fuzzer_bounded_in_time_and_memory(tmp_path, capsys):
    """120 seeded mutations of config/riser.yaml (wrong types, absurd numbers, unknown and
    missing keys, deep values, an undersized and an oversized mesh) through `riser static`:
    each ends with exit 0 or a one-line error (exit 2) within 20 s, and the peak memory of
    this process grows by less than 300 MiB over them all."""
    rng = random.Random(20)
    base = yaml.safe_load(CONFIG.read_text())
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    outcomes = {0: 0, 2: 0}
    t0 = time.monotonic()
    for k in range(120):
        data = _mutate(yaml.safe_load(yaml.safe_dump(base)), rng)
        path = tmp_path / f"m{k}.yaml"
        path.write_text(yaml.safe_dump(data))
        with time_bound(20.0):
            rc = main(["static", str(path), "--json"])
        out, err = capsys.readouterr()
        assert rc in (0, 2), (k, rc, err[-500:])
        if rc == 2:
            assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        outcomes[rc] += 1
    grew = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024   # [MiB]
    print(f"\n  config fuzz: 120 mutations in {time.monotonic() - t0:.1f} s, peak RSS grew "
          f"{grew:.0f} MiB; exit codes {outcomes}")
    assert grew < 300
    assert outcomes[2] > 40 and outcomes[0] > 5     # both kinds of outcome were exercised
