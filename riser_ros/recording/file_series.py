"""The files of a split recording: their names, when to start the next one, what each holds.

A recording is split as rosbag2 splits a bag (``--max-bag-size`` / ``--max-bag-duration``):
``<name>_0.mcap``, ``<name>_1.mcap``, ... in the run directory. The next file is started
before a batch of messages (one output sample, never half of one) once the current file holds
``max_file_size`` bytes on disk or the batch's log time is ``max_duration`` or more after the
current file's first message. A file therefore ends at the first batch boundary at or after
the limit: it exceeds ``max_file_size`` by at most one compressed chunk plus its summary, and
spans less than ``max_duration`` plus one batch. A limit of 0 means none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["FileEntry", "SplitPolicy", "file_name"]


def file_name(name: str, index: int) -> str:
    """The name of file ``index`` (from 0) of run ``name``: ``<name>_<index>.mcap``."""
    return f"{name}_{index}.mcap"


@dataclass
class FileEntry:
    """One file of a recording: path relative to the run directory, first and last message
    log time [ns] (None while empty), message count, bytes on disk [bytes]."""

    relative_path: str
    start_ns: int | None = None
    end_ns: int = 0
    message_count: int = 0
    bytes_written: int = 0

    def add(self, log_time_ns: int) -> None:
        """Count one message logged at ``log_time_ns`` [ns]."""
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns,
                                                                      log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)
        self.message_count += 1


@dataclass(frozen=True)
class SplitPolicy:
    """When to start the next file: ``max_file_size`` [bytes] and ``max_duration`` [s]
    (0: no limit)."""

    max_file_size: int = 0
    max_duration: float = 0.0

    def __post_init__(self) -> None:
        size, duration = self.max_file_size, self.max_duration
        if isinstance(size, bool) or not isinstance(size, int) or size < 0:
            raise ValueError(f"max_file_size must be an integer >= 0 [bytes], got {size!r}")
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) \
                or not math.isfinite(duration) or duration < 0:
            raise ValueError(f"max_duration must be a finite number >= 0 [s], got {duration!r}")

    @property
    def enabled(self) -> bool:
        return self.max_file_size > 0 or self.max_duration > 0

    @property
    def max_duration_ns(self) -> int:
        return int(round(self.max_duration * 1e9))

    def should_split(self, current: FileEntry, bytes_on_disk: int, next_log_time_ns: int
                     ) -> bool:
        """True if the batch whose first message is logged at ``next_log_time_ns`` [ns] goes
        to a new file; never for an empty current file."""
        if current.start_ns is None:
            return False
        if self.max_file_size and bytes_on_disk >= self.max_file_size:
            return True
        return bool(self.max_duration
                    and next_log_time_ns - current.start_ns >= self.max_duration_ns)
