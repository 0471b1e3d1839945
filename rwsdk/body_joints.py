"""Body joints by name: one alias table for the 15 joints rwsdk uses from a :class:`rwsdk.BodyTrack`.

Skeletons name the same joint differently. A track's joint names are normalized (lower case; anything
up to a ``:`` dropped, e.g. ``mixamorig:``; ``_``, ``-``, ``.`` and spaces removed; a known rig prefix
dropped: ``CC_Base_`` (Reallusion iClone / Character Creator), ``Bip01`` / ``Bip001`` (3ds Max Biped))
and matched against the aliases below, in priority order. They cover:

- CMU BVH, bvh11 naming (LeftHip, LeftKnee, LeftAnkle, LeftToe, LeftShoulder, LeftElbow, LeftWrist);
- CMU cgspeed / Mixamo / LAFAN1 (Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToe(Base), LeftArm,
  LeftForeArm, LeftHand; their ``LeftShoulder`` is the clavicle, so ``LeftArm`` comes first);
- SMPL / SMPL-H (pelvis, left_hip, left_knee, left_ankle, left_foot, left_shoulder, left_elbow, left_wrist);
- Reallusion CC_Base and 3ds Max Biped (L_Thigh, L_Calf, L_Foot, L_ToeBase / L Toe0, L_Upperarm,
  L_Forearm, L_Hand);
- Unreal Engine mannequin (pelvis, thigh_l, calf_l, foot_l, ball_l, upperarm_l, lowerarm_l, hand_l).

A name already taken by an earlier joint is skipped: SMPL's ``left_foot`` is the toe while Mixamo's
``LeftFoot`` is the ankle.
"""

from __future__ import annotations

from rwsdk.errors import ValidationError

_RIG_PREFIXES = ("ccbase", "bip001", "bip01")


def _side(joint: str, left: tuple[str, ...]) -> tuple[str, ...]:
    """The right-side aliases of a left-side list (left/l prefixes and suffixes swapped)."""
    out = []
    for a in left:
        if a.startswith("left"):
            out.append("right" + a[4:])
        elif a.endswith("l") and a[:-1] in _SUFFIXED:
            out.append(a[:-1] + "r")
        elif a.startswith("l"):
            out.append("r" + a[1:])
        else:
            raise AssertionError(f"{joint}: alias {a!r} has no side marker")
    return tuple(out)


# Unreal-style names carry the side as a suffix (thigh_l -> "thighl")
_SUFFIXED = {"thigh", "calf", "foot", "ball", "upperarm", "lowerarm", "hand"}
_LEFT: dict[str, tuple[str, ...]] = {
    "hip": ("lefthip", "leftupleg", "lhip", "lthigh", "thighl"),
    "knee": ("leftknee", "leftleg", "lknee", "lshin", "lcalf", "calfl"),
    "ankle": ("leftankle", "leftfoot", "lankle", "lfoot", "footl"),
    "toe": ("lefttoe", "lefttoebase", "lefttoes", "leftfoot", "ltoe", "ltoebase", "ltoe0", "balll"),
    "shoulder": ("leftarm", "leftupperarm", "leftshoulder", "lshoulder", "lupperarm", "upperarml"),
    "elbow": ("leftforearm", "leftelbow", "lelbow", "lforearm", "lowerarml"),
    "wrist": ("leftwrist", "lefthand", "lwrist", "lhand", "handl"),
}

ALIASES: dict[str, tuple[str, ...]] = {"pelvis": ("pelvis", "hips", "hip", "root")}
for _part in ("hip", "knee", "ankle", "toe"):
    ALIASES[f"left_{_part}"] = _LEFT[_part]
for _part in ("hip", "knee", "ankle", "toe"):
    ALIASES[f"right_{_part}"] = _side(f"right_{_part}", _LEFT[_part])
for _part in ("shoulder", "elbow", "wrist"):
    ALIASES[f"left_{_part}"] = _LEFT[_part]
for _part in ("shoulder", "elbow", "wrist"):
    ALIASES[f"right_{_part}"] = _side(f"right_{_part}", _LEFT[_part])

BODY_JOINTS = tuple(ALIASES)


def normalize(name: str) -> str:
    """A joint name as the alias table spells it (see the module docstring)."""
    name = name.rsplit(":", 1)[-1].lower()
    for ch in "_-. ":
        name = name.replace(ch, "")
    for prefix in _RIG_PREFIXES:
        if name.startswith(prefix) and len(name) > len(prefix):
            return name[len(prefix) :]
    return name


def match_joints(names: tuple[str, ...], wanted: tuple[str, ...]) -> dict[str, int]:
    """Index in ``names`` of each body joint of ``wanted`` (a subset of :data:`BODY_JOINTS`).

    Raises:
        ValidationError: a wanted joint is not a body joint, or has no alias among ``names`` (the error lists
            what was looked for and the track's names).
    """
    unknown = sorted(set(wanted) - set(ALIASES))
    if unknown:
        raise ValidationError("match_joints.wanted", f"body joints among {list(BODY_JOINTS)}", repr(unknown))
    normed = [normalize(n) for n in names]
    used: set[int] = set()
    out: dict[str, int] = {}
    for joint, aliases in ALIASES.items():
        if joint not in wanted:
            continue
        for alias in aliases:
            idx = [i for i, n in enumerate(normed) if n == alias and i not in used]
            if idx:
                out[joint] = idx[0]
                used.add(idx[0])
                break
        else:
            raise ValidationError(f"BodyTrack.joint_names (body joint {joint!r})", f"one of {list(aliases)}", f"{list(names)}")
    return out


def find_joints(names: tuple[str, ...], wanted: tuple[str, ...]) -> dict[str, int] | None:
    """:func:`match_joints`, or None when some wanted joint is not named in ``names``."""
    try:
        return match_joints(names, wanted)
    except ValidationError:
        return None
