"""rosbag2 bag information (metadata version 9, as Jazzy writes it) for MCAP bags of one file or
split into several.

The layout follows rosbag2_storage's ``YAML::convert<BagMetadata>::encode``: version,
storage_identifier, duration {nanoseconds}, starting_time {nanoseconds_since_epoch},
message_count, topics_with_message_count [{topic_metadata {name, type, serialization_format,
offered_qos_profiles (a list in v9), type_description_hash}, message_count}],
compression_format, compression_mode, relative_file_paths, files [{path, starting_time,
duration, message_count}], custom_data, ros_distro.

``metadata.yaml`` wraps that map in ``rosbag2_bagfile_information``; the MCAP metadata record
``rosbag2`` holds the bare map under the key ``serialized_metadata`` (rosbag2_storage_mcap's
``update_metadata``), which is what ``ros2 bag info`` decodes when it reads the MCAP alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

__all__ = ["METADATA_VERSION", "TopicEntry", "bag_information", "metadata_file_yaml",
           "serialized_metadata"]

METADATA_VERSION = 9


@dataclass
class TopicEntry:
    """One recorded topic: name, ``pkg/msg/Type``, offered QoS maps, RIHS01 hash, count."""

    name: str
    type_name: str
    qos_profiles: list[dict[str, Any]]
    type_hash: str
    message_count: int = 0


def _file_item(path: str, start_ns: int, end_ns: int, message_count: int) -> dict[str, Any]:
    if end_ns < start_ns:
        raise ValueError(f"{path}: end time {end_ns} ns precedes start time {start_ns} ns")
    return {"path": path, "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
            "duration": {"nanoseconds": int(end_ns - start_ns)},
            "message_count": int(message_count)}


def bag_information(*, relative_path: str | None = None, topics: Sequence[TopicEntry],
                    message_count: int, start_ns: int, end_ns: int, ros_distro: str = "jazzy",
                    custom_data: Mapping[str, str] | None = None,
                    files: Sequence[tuple[str, int, int, int]] | None = None
                    ) -> dict[str, Any]:
    """The BagMetadata map of a bag of one MCAP file (``relative_path``) or of several
    (``files``: (relative path, first and last log time [ns], message count) per file, in
    order, as rosbag2 lists a split bag).

    ``start_ns``/``end_ns`` are the first and last message log times [ns] of the whole bag
    (0, 0 for an empty bag); duration = end - start [ns].
    """
    if end_ns < start_ns:
        raise ValueError(f"end time {end_ns} ns precedes start time {start_ns} ns")
    if files is None:
        if relative_path is None:
            raise ValueError("bag_information needs relative_path or files")
        files = [(relative_path, start_ns, end_ns, message_count)]
    items = [_file_item(*f) for f in files]
    duration = {"nanoseconds": int(end_ns - start_ns)}
    starting = {"nanoseconds_since_epoch": int(start_ns)}
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": duration,
        "starting_time": starting,
        "message_count": int(message_count),
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type_name,
                                "serialization_format": "cdr",
                                "offered_qos_profiles": [dict(q) for q in t.qos_profiles],
                                "type_description_hash": t.type_hash},
             "message_count": int(t.message_count)}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [item["path"] for item in items],
        "files": items,
        "custom_data": {str(k): str(v) for k, v in (custom_data or {}).items()},
        "ros_distro": ros_distro,
    }


class _IndentedDumper(yaml.SafeDumper):
    """Block YAML with sequences indented under their key, like yaml-cpp's emitter."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        return super().increase_indent(flow, False)


def _dump(data: Any) -> str:
    return yaml.dump(data, Dumper=_IndentedDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1 << 16)


def metadata_file_yaml(info: Mapping[str, Any]) -> str:
    """Text of ``metadata.yaml``: the map under ``rosbag2_bagfile_information``."""
    return _dump({"rosbag2_bagfile_information": dict(info)})


def serialized_metadata(info: Mapping[str, Any]) -> str:
    """Text of the ``serialized_metadata`` entry of the MCAP ``rosbag2`` metadata record."""
    return _dump(dict(info))
