"""How a run is carried out, each key declared once: ``node.*`` (pacing, outputs),
``recording.*``, ``analysis.*``, ``control.*`` and ``live.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..config_fields import Section, check, declare

#: The MCAP chunk compressions (recording.compression).
COMPRESSIONS = ("none", "lz4", "zstd")


@dataclass(frozen=True)
class NodeConfig(Section):
    """The ROS node's pacing and outputs."""

    SECTION = "node"
    publish_rate: float = declare(50.0, "Hz", "output publish rate (timer rate)", "(0.5, 1000]",
                                  runtime=True)
    realtime_factor: float = declare(1.0, "-", "simulated / clock time: 1 wall clock, k: "
                                     "k times faster, 0: as fast as possible", "[0, 1000]",
                                     runtime=True)
    max_catchup_steps: int = declare(2000, "-", "most solver steps per timer tick; beyond: "
                                     "overrun", "[1, 1000000]", runtime=True)
    diagnostics_rate: float = declare(1.0, "Hz", "/diagnostics publish rate", "(0.05, 100]",
                                      runtime=True)
    publish_clock: bool = declare(True, "-", "publish /clock with the simulated time (not "
                                  "with use_sim_time)", runtime=True)
    executor: str = declare("events", "-", "rclpy executor that spins riser_node: events "
                            "(rclpy.experimental.EventsExecutor, Jazzy's C++ event queue: "
                            "about half the CPU of the other at 50 Hz) or single_threaded "
                            "(rclpy.executors.SingleThreadedExecutor, which rebuilds its wait "
                            "set of every timer, subscription, service and QoS event at each "
                            "wait)")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.executor in ("events", "single_threaded"), "node.executor",
              f"must be one of events, single_threaded, got {self.executor!r}")


@dataclass(frozen=True)
class RecordingConfig(Section):
    """MCAP recording."""

    SECTION = "recording"
    enabled: bool = declare(True, "-", "record every run to MCAP")
    directory: str = declare("runs", "-", "directory in which each run's recording "
                                    "folder is made")
    chunk_size: int = declare(262144, "bytes", "MCAP chunk size", "[1024, 268435456]")
    max_file_size: int = declare(0, "bytes", "split the recording into a new file once the "
                                 "current one holds this much (0: no limit)", "[0, 1e15]")
    max_duration: float = declare(0.0, "s", "split the recording into a new file once the "
                                  "current one spans this long in log time (0: no limit)",
                                  "[0, 1e9]")
    writer: str = declare("auto", "-", "who encodes and writes: process (a child process, "
                          "off the run's core; it finishes the file even if the run is "
                          "killed), thread (a writer thread in the run's process) or auto "
                          "(process for riser_node, thread for riser sim, whose solver runs "
                          "faster than a child can write)")
    compression: str = declare("zstd", "-", "MCAP chunk compression: none, lz4 or zstd")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.writer in ("auto", "process", "thread"), "recording.writer",
              f"must be one of auto, process, thread, got {self.writer!r}")
        check(self.compression in COMPRESSIONS, "recording.compression",
              f"must be one of {', '.join(COMPRESSIONS)}, got {self.compression!r}")


@dataclass(frozen=True)
class AnalysisConfig(Section):
    """Statistics of a run."""

    SECTION = "analysis"
    transient: float = declare(5.0, "s", "start-up skipped by the statistics (RMS, spectra, "
                               "modes)", "[0, 1e6]")


@dataclass(frozen=True)
class ControlConfig(Section):
    """Who may control the running node (docs/security.md): with both false, a node on a
    shared domain can still be fed inputs, but not reset, paused, made to record or
    reconfigured. Read by the node only."""

    SECTION = "control"
    services: bool = declare(True, "-", "offer the ~/reset, ~/pause and ~/record services "
                             "(false: not created)")
    parameters_writable: bool = declare(True, "-", "accept parameter sets at run time "
                                        "(false: every set is refused with a reason)")


@dataclass(frozen=True)
class LiveConfig(Section):
    """The live view: the run's topics served over the Foxglove WebSocket protocol
    (riser_ros.live; plain data here: the core imports no server)."""

    SECTION = "live"
    enabled: bool = declare(False, "-", "riser_node serves its recorded topics (the same "
                            "schemas and CDR bytes) to Foxglove over WebSocket on live.host:"
                            "live.port (riser sim --live and riser replay --live serve "
                            "without it)")
    host: str = declare("127.0.0.1", "-", "address the live server binds: 127.0.0.1 exposes "
                        "nothing beyond this machine; 0.0.0.0 every interface")
    port: int = declare(8765, "-", "TCP port of the live server (0: a free port, printed)",
                        "[0, 65535]")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(bool(self.host.strip()), "live.host", "must not be empty")
