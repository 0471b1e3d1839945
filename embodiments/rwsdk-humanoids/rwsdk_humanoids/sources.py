"""Human body keypoints from a demo's :class:`rwsdk.BodyTrack`, by joint-name aliases.

The humanoid vocabulary (:data:`rwsdk_humanoids.spec.HUMAN_JOINTS`) is matched against the track's
joint names lower-cased with ``_``, ``-``, ``.``, spaces and any ``prefix:`` removed. The aliases cover
the CMU BVH (bvh11 naming: LeftHip, LeftKnee, LeftAnkle, LeftToe, LeftShoulder...), the common
Mixamo/CMU-cgspeed naming (LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, LeftArm, LeftForeArm,
LeftHand) and SMPL / SMPL-H (left_hip, left_knee, left_ankle, left_foot, left_shoulder, ...).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.body import BodyTrack
from rwsdk.errors import ValidationError

# candidates in priority order; a name already used by an earlier joint is skipped (SMPL's
# "left_foot" is the toe, Mixamo's "LeftFoot" is the ankle)
ALIASES: dict[str, tuple[str, ...]] = {
    "pelvis": ("pelvis", "hips", "hip", "root"),
    "left_hip": ("lefthip", "leftupleg", "lhip", "lthigh"),
    "left_knee": ("leftknee", "leftleg", "lknee", "lshin"),
    "left_ankle": ("leftankle", "leftfoot", "lankle", "lfoot"),
    "left_toe": ("lefttoe", "lefttoebase", "lefttoes", "leftfoot", "ltoe"),
    "right_hip": ("righthip", "rightupleg", "rhip", "rthigh"),
    "right_knee": ("rightknee", "rightleg", "rknee", "rshin"),
    "right_ankle": ("rightankle", "rightfoot", "rankle", "rfoot"),
    "right_toe": ("righttoe", "righttoebase", "righttoes", "rightfoot", "rtoe"),
    "left_shoulder": ("leftarm", "leftupperarm", "leftshoulder", "lshoulder"),
    "left_elbow": ("leftforearm", "leftelbow", "lelbow"),
    "left_wrist": ("leftwrist", "lefthand", "lwrist"),
    "right_shoulder": ("rightarm", "rightupperarm", "rightshoulder", "rshoulder"),
    "right_elbow": ("rightforearm", "rightelbow", "relbow"),
    "right_wrist": ("rightwrist", "righthand", "rwrist"),
}


def _norm(name: str) -> str:
    name = name.rsplit(":", 1)[-1].lower()
    for ch in "_-. ":
        name = name.replace(ch, "")
    return name


def match_joints(names: tuple[str, ...], wanted: tuple[str, ...]) -> dict[str, int]:
    """Index in ``names`` of each humanoid joint of ``wanted``.

    Raises:
        ValidationError: a wanted joint has no alias among ``names`` (lists what was looked for).
    """
    normed = [_norm(n) for n in names]
    used: set[int] = set()
    out: dict[str, int] = {}
    for joint in ALIASES:
        if joint not in wanted:
            continue
        for alias in ALIASES[joint]:
            idx = [i for i, n in enumerate(normed) if n == alias and i not in used]
            if idx:
                out[joint] = idx[0]
                used.add(idx[0])
                break
        else:
            raise ValidationError(
                f"BodyTrack.joint_names (humanoid joint {joint!r})", f"one of {list(ALIASES[joint])}", f"{list(names)}"
            )
    return out


def body_keypoints(body: BodyTrack, wanted: tuple[str, ...]) -> NDArray[np.float64]:
    """(T, len(wanted), 3) [m] positions of the humanoid joints ``wanted`` (in the track's frame)."""
    idx = match_joints(body.joint_names, wanted)
    return body.positions[:, [idx[j] for j in wanted]].astype(float)
