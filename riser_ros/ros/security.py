"""ROS 2 security (SROS2) as the executables meet it: asked for, but maybe not available.

With ``ROS_SECURITY_ENABLE=true`` rcl looks up the enclave's keys in
``ROS_SECURITY_KEYSTORE`` and, with ``ROS_SECURITY_STRATEGY=Enforce``, refuses to start
without them; the rmw must also be built with DDS Security (the PyPI Fast DDS 2.14 is not:
"This Fast DDS version doesn't have the security libraries"). Either way rcl fails closed,
raising from ``rclpy.init`` or from the node's creation. :func:`security_failure` turns such
a failure into the one line the executables print (exit status 1) instead of a traceback.
How to run the node under SROS2 on a full ROS install: docs/security.md.
"""

from __future__ import annotations

import os
import re
import warnings

__all__ = ["requested", "security_failure", "quiet_teardown"]


def requested() -> bool:
    """Whether ROS security is asked for (ROS_SECURITY_ENABLE=true)."""
    return os.environ.get("ROS_SECURITY_ENABLE", "").strip().lower() == "true"


def security_failure(exc: BaseException, program: str) -> str | None:
    """The one-line error for an rcl failure ``exc`` of ``program`` while security is
    requested, or None when security is not asked for (the failure is then something else)."""
    if not requested() or not isinstance(exc, RuntimeError):
        return None
    text = re.sub(r",? at /\S+:\d+", "", " ".join(str(exc).split()))
    keystore = os.environ.get("ROS_SECURITY_KEYSTORE") or "(no ROS_SECURITY_KEYSTORE)"
    return (f"{program}: ROS security was requested (ROS_SECURITY_ENABLE=true, keystore "
            f"{keystore}) but cannot be used: {text}; see docs/security.md")


def quiet_teardown() -> None:
    """When security is asked for: no RuntimeWarning from rclpy tearing down a node that rcl
    could not create (it would print two lines of source beside the one-line error)."""
    if requested():
        warnings.filterwarnings("ignore", message="Failed to fini rosout publisher",
                                category=RuntimeWarning)
