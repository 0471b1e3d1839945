"""Human body keypoints from a demo's :class:`rwsdk.BodyTrack`, by joint-name aliases.

The humanoid vocabulary (:data:`rwsdk.embodiments.humanoid.spec.HUMAN_JOINTS`) is the core's body-joint table,
matched by :func:`rwsdk.body_joints.match_joints` (CMU bvh11 and cgspeed, Mixamo, LAFAN1, SMPL / SMPL-H,
Reallusion CC_Base, 3ds Max Biped and Unreal mannequin naming; see :mod:`rwsdk.body_joints`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.body_joints import ALIASES, match_joints
from rwsdk.core.body import BodyTrack

__all__ = ["ALIASES", "body_keypoints", "match_joints"]


def body_keypoints(body: BodyTrack, wanted: tuple[str, ...]) -> NDArray[np.float64]:
    """(T, len(wanted), 3) [m] positions of the humanoid joints ``wanted`` (in the track's frame)."""
    idx = match_joints(body.joint_names, wanted)
    return body.positions[:, [idx[j] for j in wanted]].astype(float)
