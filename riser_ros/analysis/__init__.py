"""Replay analysis of recordings (``riser analyze``): envelopes, spectra, transfer functions,
plots, CSV export and run comparison. Needs numpy, scipy, matplotlib and the recording layer;
no ROS graph.

>>> from riser_ros.analysis import analyze, format_summary
>>> summary = analyze("runs/demo", "runs/demo/analysis", topics_csv=["displacements"])
>>> print(format_summary(summary))
"""

from __future__ import annotations

import importlib

#: The package's names and the module of each, imported on first use (PEP 562): importing one
#: light module of the package (``riser sim``'s progress bar) must not load matplotlib and
#: scipy.signal (2 s on a loaded machine) through the others.
_EXPORTS = {
    "KEY_FIGURES": "compare", "comparison": "compare", "differences": "compare",
    "OUTPUT_COLUMNS": "dataset", "Dataset": "dataset", "Recovery": "dataset",
    "Series": "dataset", "load_dataset": "dataset",
    "CSV_TOPICS": "export", "csv_columns": "export", "export_csv": "export",
    "analyze": "report", "analyze_recording": "report", "export_topics": "report",
    "format_summary": "report", "write_plots": "report",
    "TRANSFER_INPUTS": "summary", "TRANSFER_RESPONSES": "summary", "Analysis": "summary",
    "analyse": "summary",
    "TransferFunction": "transfer", "transfer_function": "transfer",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
