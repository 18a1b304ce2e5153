"""The live view: a run's topics served over the Foxglove WebSocket protocol, no ROS needed.

A layer beside ``analysis/`` and ``sweep/``: it takes the run format (topic table, ros2msg
schemas, CDR encoding) from :mod:`riser_ros.recording` and is used by the node
(``live.enabled``) and by the ``riser`` command (``riser sim --live``, ``riser replay
--live``). The model core knows only the ``live.*`` keys (plain data); nothing below this
package imports the server (``foxglove-sdk``).

- :mod:`.server`: :class:`~.server.LiveServer`, the WebSocket server as a message sink with the
  recorder's API, so a :class:`~riser_ros.recording.run_recorder.RunRecorder` over it serves
  what a recording of the run holds: the same channels, schemas, bytes and log times.
- :mod:`.pace`: wall-clock pacing, so a person can watch an offline run or a replay.
- :mod:`.sim`: ``riser sim --live``; :mod:`.replay`: ``riser replay --live``.
"""

from .server import SUBPROTOCOL, LiveServer, open_live_run

__all__ = ["SUBPROTOCOL", "LiveServer", "open_live_run"]
