"""CSV export of recorded topics: one row per sample, ``time_s`` then one column per value.

Output topics get per-node columns, node index zero-padded to three digits (more if needed):
``displacements`` -> u_000, v_000, w_000, u_001, ... [m]; ``bending_moments`` -> mx_000,
my_000, ... [N m]; ``tension`` -> te_000 (effective), tw_000 (wall), ... [N]; ``fatigue`` ->
damage_rate_000 [1/year], damage_000 [-], angle_000 [deg], ... Inputs:
``current`` -> cx, cy [m/s]; ``flow_rate`` [m^3/s]; ``top_tension`` [N]. Times are seconds
from the start of the recording.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .dataset import Dataset, topic_key
from .progress import TextProgress

__all__ = ["CSV_TOPICS", "csv_columns", "export_csv"]

_OUTPUT_NAMES = {"displacements": ("u", "v", "w"), "bending_moments": ("mx", "my"),
                 "tension": ("te", "tw"), "fatigue": ("damage_rate", "damage", "angle")}
_INPUT_NAMES = {"current": ("cx", "cy"), "flow_rate": ("flow_rate",),
                "top_tension": ("top_tension",), "vessel_offset": ("offset_x", "offset_y")}
#: Topics that can be exported.
CSV_TOPICS = tuple(_OUTPUT_NAMES) + tuple(_INPUT_NAMES)
_CHUNK = 2000


def csv_columns(topic: str, n_nodes: int) -> list[str]:
    """The header of a topic's CSV: ``time_s`` then its value columns."""
    key = topic_key(topic)
    if key in _OUTPUT_NAMES:
        width = max(3, len(str(n_nodes - 1)))
        return ["time_s"] + [f"{c}_{i:0{width}d}" for i in range(n_nodes)
                             for c in _OUTPUT_NAMES[key]]
    if key in _INPUT_NAMES:
        return ["time_s", *_INPUT_NAMES[key]]
    raise ValueError(f"cannot export topic {topic!r} (exportable: {', '.join(CSV_TOPICS)})")


def export_csv(ds: Dataset, topic: str, path: str | Path, *, progress: bool = False) -> int:
    """Write ``topic`` of ``ds`` to ``path`` as CSV; returns the number of data rows.
    ValueError if the topic cannot be exported or was not recorded."""
    key = topic_key(topic)
    header = csv_columns(key, ds.n_nodes)
    if key in _OUTPUT_NAMES:
        series = ds.outputs.get(key)
        if series is None:
            raise ValueError(f"topic {key!r} is not in the recording (or was not loaded)")
        time, values = series.time, series.values.reshape(series.values.shape[0], -1)
    else:
        series = ds.inputs.get(key)
        if series is None:
            raise ValueError(f"input topic {key!r} is not in the recording")
        time, values = series.time, series.values.reshape(series.values.shape[0], -1)
    if values.shape[1] != len(header) - 1:
        raise ValueError(f"{key}: {values.shape[1]} values per sample, header has "
                         f"{len(header) - 1} columns")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fmt = ["%.6f"] + ["%.10g"] * values.shape[1]
    bar = TextProgress(time.size, f"writing {path.name}", enabled=progress, unit="rows")
    with open(path, "w", encoding="ascii", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for start in range(0, time.size, _CHUNK):
            stop = min(start + _CHUNK, time.size)
            block = np.column_stack([time[start:stop], values[start:stop]])
            np.savetxt(f, block, fmt=fmt, delimiter=",")
            bar.update(stop)
    bar.close()
    return int(time.size)
