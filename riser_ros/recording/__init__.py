"""MCAP recordings in the rosbag2 conventions (profile ros2, cdr channels, ros2msg schemas,
metadata.yaml version 9) and the run format of the package; no solver logic, no ROS imports.

Typical use (payloads are CDR bytes, e.g. from :mod:`.cdr`; times in [ns])::

    from riser_ros.recording import Recorder, read_recording, run_format
    from riser_ros.recording.cdr import encode_float64
    rec = Recorder("demo", directory="runs", config=config_yaml_text)
    rec.add_topic("/flow_rate", "std_msgs/msg/Float64", run_format.INPUT_QOS)
    rec.write("/flow_rate", encode_float64(1e-4), log_time_ns)
    rec.close()                                   # runs/demo/demo_0.mcap + metadata.yaml
    # Recorder(..., max_file_size=..., max_duration=...) splits: demo_1.mcap, demo_2.mcap, ...
    for topic, log_time_ns, data, *_ in read_recording("runs/demo"):
        ...

A whole run (outputs, inputs, clock, marker) is written by
:class:`riser_ros.recording.run_recorder.RunRecorder`.
"""

from . import run_format
from .bag_metadata import METADATA_VERSION, bag_information, metadata_file_yaml
from .bounded_reader import DamagedRecordingError
from .decoding import DECODERS, RecordedMessage
from .definitions import (SEPARATOR, MessageDefinitionError, message_definition,
                          msg_dependencies, type_description_hash)
from .qos import qos_profile_dict, qos_profiles_yaml
from .reader import (IncompleteRecordingError, RecordingSummary, is_complete,
                     read_attachment, read_config_text, read_metadata_records,
                     read_recording, read_run_metadata, recording_summary)
from .recorder import Recorder, RecorderStatus
from .run_format import CONFIG_ATTACHMENT_NAME, RUN_METADATA_NAME, Qos
from .salvage import Salvage, SalvageReport, salvage_report
from .sources import recording_files, resolve_recording

__all__ = ["run_format", "METADATA_VERSION", "bag_information", "metadata_file_yaml",
           "DECODERS", "RecordedMessage", "SEPARATOR", "MessageDefinitionError",
           "message_definition", "msg_dependencies", "type_description_hash",
           "qos_profile_dict", "qos_profiles_yaml", "IncompleteRecordingError",
           "RecordingSummary", "is_complete", "read_attachment", "read_config_text",
           "read_metadata_records", "read_recording", "read_run_metadata", "recording_summary",
           "CONFIG_ATTACHMENT_NAME", "RUN_METADATA_NAME", "Qos", "Recorder", "RecorderStatus",
           "Salvage", "SalvageReport", "salvage_report", "recording_files", "resolve_recording",
           "DamagedRecordingError"]
