"""Which embodiments can be retimed: the ``retime`` option of ``retarget``, shared by ``rwsdk replay`` and ``rwsdk run``.

Arms take ``retarget(demo, retime=True)`` (:mod:`rwsdk.embodiments.arm.retime`): where the joint velocity limits
make the arm lag, the demo is slowed down there and ``trajectory.metadata["source_time"]`` maps each trajectory
frame back to the demo's clock. Embodiments whose ``retarget`` has no such option (hands, humanoids, third-party
plugins) are retargeted as before.
"""

from __future__ import annotations

import inspect
from typing import Any


def supports_retime(embodiment: Any) -> bool:
    """Whether ``embodiment.retarget`` takes a ``retime`` keyword (read from its signature)."""
    try:
        params = inspect.signature(embodiment.retarget).parameters
    except (TypeError, ValueError):  # a builtin or C callable: no signature to read, so no option to pass
        return False
    return "retime" in params


def retime_option(embodiment: Any, retime: bool) -> dict[str, Any]:
    """``{"retime": True}`` for an embodiment whose ``retarget`` takes a ``retime`` option (the arms), else ``{}``."""
    return {"retime": True} if retime and supports_retime(embodiment) else {}
