"""Reader for BVH (Biovision Hierarchy) motion capture files into a world-frame body track.

Why a parser of our own: BVH is a small text format (a joint tree, then one line of channel
values per frame), and the reader must report malformed files with the line and channel at fault
through :class:`rwsdk.errors.FileFormatError`. Of the PyPI parsers, ``bvh`` (0.3) was last
released in 2017 and ``bvhtoolbox`` in 2020; the maintained ones (``bvhio``, ``pybvh``) bring
their own transform classes and error types. Parsing is ~250 lines here (:mod:`._bvh_parse`),
forward kinematics uses :mod:`scipy.spatial.transform` (:mod:`._bvh_fk`).

What comes out: a :class:`rwsdk.BodyTrack` with one joint per ROOT / JOINT entry (End Sites are
dropped unless ``end_sites=True``, which adds them as joints ``<parent>_End``), world positions
(T, J, 3) [m] in a z-up world, parents, the first root's pose (T, 4, 4), and timestamps
``i * Frame Time`` [s]. No hands: BVH finger joints are not MediaPipe keypoints.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conventions import make_pose
from rwsdk.core.body import BodyTrack
from rwsdk.core.demo import HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_readers._bvh_fk import R_ZUP_FROM_YUP, choose_units, end_site_positions, forward_kinematics, rest_positions
from rwsdk_readers._bvh_parse import BvhFile, parse_bvh
from rwsdk_readers._common import check_clock, check_options, license_beside

OPTIONS = ("units", "up_axis", "end_sites", "license", "reference_frame")
# a first frame whose joints move, in the median over joints, this many times farther to frame 1 than in any
# later frame-to-frame step (and at least REFERENCE_MIN_STEP) is an exporter's reference pose, not motion:
# CMU conversions put the ASF default pose first (median joint step to frame 1: 0.13 m, 4-5x any later one,
# on a walk and a run at 120 Hz; real first frames measured 0.2-0.8x)
REFERENCE_RATIO = 3.0
REFERENCE_MIN_STEP = 0.05  # [m]


def reference_first_frame(positions: np.ndarray) -> tuple[bool, float, float]:
    """Whether frame 0 of joint positions (T, J, 3) [m] is a reference pose: (verdict, its median joint step
    to frame 1 [m], that step over the largest later one); see :data:`REFERENCE_RATIO`."""
    if len(positions) < 3:
        return False, 0.0, 0.0
    steps = np.median(np.linalg.norm(np.diff(positions, axis=0), axis=-1), axis=1)  # (T-1,) median joint step
    later = float(steps[1:].max())
    ratio = float(steps[0] / later) if later > 0 else np.inf
    return bool(steps[0] >= REFERENCE_MIN_STEP and ratio >= REFERENCE_RATIO), float(steps[0]), ratio


def _end_site_names(bvh: BvhFile) -> list[str]:
    taken = set(bvh.names)
    names = []
    for j, _ in bvh.end_sites:
        base = name = f"{bvh.names[j]}_End"
        k = 2
        while name in taken:
            name, k = f"{base}{k}", k + 1
        taken.add(name)
        names.append(name)
    return names


def _rotation_orders(bvh: BvhFile) -> dict[str, int]:
    """How many joints use each rotation order, e.g. ``{"ZYX": 25, "ZXY": 6}``."""
    orders = ("".join(c[0] for c in chans if c.endswith("rotation")) or "none" for chans in bvh.channels)
    return dict(Counter(orders))


class BvhReader:
    """``rwsdk.readers`` plugin ``bvh``: BVH files -> :class:`HOIDemo` with a body, frame ``world``."""

    name = "bvh"

    def sniff(self, path: Path) -> bool:
        """A ``.bvh`` file whose first line is ``HIERARCHY`` (reads 64 bytes)."""
        try:
            path = Path(path)
            if not (path.is_file() and path.suffix.lower() == ".bvh"):
                return False
            with path.open("rb") as fh:
                head = fh.read(64)
            return head.lstrip(b"\xef\xbb\xbf").lstrip().startswith(b"HIERARCHY")
        except OSError:
            return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read a BVH file.

        Options:
            units: ``"auto"`` (default), ``"m"``, ``"cm"``, ``"mm"``, ``"inch"`` / ``"in"`` or ``"cmu"``
                (CMU ASF unit, 1/0.45 inch). ``auto`` takes the one unit that makes the rest-pose
                height a standing adult's (1.2-2.3 m) and fails otherwise.
            up_axis: ``"y"`` (default, the BVH convention) or ``"z"`` (file already z-up).
            end_sites: add End Sites as joints (default False).
            license: licence to record when no LICENSE file sits beside the file.
            reference_frame: ``"auto"`` (default): drop frame 0 when it is an exporter's reference pose (the
                median joint step to frame 1 >= 3x any later frame's and >= 5 cm; CMU conversions start with the
                ASF default pose); ``"keep"``: never drop it. The provenance says which.
        """
        check_options(self.name, options, OPTIONS)
        path = Path(path)
        up_axis = str(options.get("up_axis", "y")).lower()
        if up_axis not in ("y", "z"):
            raise ValidationError("bvh reader option up_axis", "'y' or 'z'", repr(options.get("up_axis")))
        bvh = parse_bvh(path)
        up = "xyz".index(up_axis)
        rest = rest_positions(bvh)
        height = float(np.ptp(rest[:, up]))
        unit, scale, reason = choose_units(str(options.get("units", "auto")), height)
        C = R_ZUP_FROM_YUP if up_axis == "y" else np.eye(3)

        R_w, p_w = forward_kinematics(bvh)
        names, parents = list(bvh.names), list(bvh.parents)
        positions = p_w
        with_ends = bool(options.get("end_sites", False))
        if with_ends and bvh.end_sites:
            positions = np.concatenate([p_w, end_site_positions(bvh, R_w, p_w)], axis=1)
            names += _end_site_names(bvh)
            parents += [j for j, _ in bvh.end_sites]
        positions = (positions @ C.T) * scale
        root_pose = make_pose(C @ R_w[:, 0], (p_w[:, 0] @ C.T) * scale)
        t = np.arange(len(bvh.motion)) * bvh.frame_time
        clock = check_clock(path, t, hint=f"Frame Time {bvh.frame_time:g} s is the seconds per frame")
        mode = options.get("reference_frame", "auto")
        if mode not in ("auto", "keep"):
            raise ValidationError("bvh reader option reference_frame", "'auto' or 'keep'", repr(mode))
        is_ref, jump, ratio = reference_first_frame(positions)
        if mode == "auto" and is_ref:  # timestamps keep the file's clock (the first kept frame is at dt)
            positions, root_pose, t = positions[1:], root_pose[1:], t[1:]
            reference = (
                f"frame 0 dropped: a reference pose (median joint step {jump:.3f} m to frame 1, {ratio:.1f}x any later one)"
            )
        else:
            reference = "frame 0 kept" + (" (reference_frame='keep')" if is_ref else "")
        body = BodyTrack(tuple(names), t, positions, parents=tuple(parents), root_pose=root_pose, skeleton="bvh")
        conversions = [
            "Euler angles [deg] -> rotation matrices (scipy), per joint in its file channel order, intrinsic",
            "forward kinematics: world = parent @ Trans(OFFSET + position channels) @ Rot",
            f"lengths {unit} -> m (x {scale:.9g})",
            "y-up -> z-up: exact +90 deg rotation about x, (x, y, z) -> (x, -z, y)"
            if up_axis == "y"
            else "none for axes (file declared z-up)",
            f"Frame Time {bvh.frame_time:g} s -> timestamps i * dt",
            clock,
        ]
        if with_ends and bvh.end_sites:
            conversions.append(f"{len(bvh.end_sites)} End Sites added as joints named <parent>_End")
        provenance = {
            "dataset": f"BVH motion capture ({path.name})",
            "license": license_beside(path, options.get("license")),
            "quaternion_order_read": "none: BVH stores Euler angles [deg]; rotation orders read " + str(_rotation_orders(bvh)),
            "frame_read": f"BVH world, {up_axis}-up, lengths in {unit}",
            "conversions": conversions,
            "units_decision": reason,
            "end_sites": (
                f"added as {len(bvh.end_sites)} joints"
                if with_ends
                else f"{len(bvh.end_sites)} End Sites dropped (end_sites=True keeps them)"
            ),
            "frames": len(bvh.motion),
            "frame_time_s": bvh.frame_time,
            "joints": len(names),
            "root_pose": f"pose of root {bvh.names[0]!r}: its BVH-local axes -> z-up world",
            "floor": "not shifted: z = 0 is the file's floor level (y = 0) after conversion",
            "reference_frame": reference,
        }
        return HOIDemo(timestamps=t, body=body, frame="world", provenance=provenance)

    def describe(self) -> dict[str, str]:
        return {
            "format": "BVH (Biovision Hierarchy) text: HIERARCHY + MOTION",
            "quaternion_order": "none read: Euler angles [deg] in each joint's channel order (any order, intrinsic)",
            "frame": "reads the BVH world (y-up by default, up_axis='z' for z-up files); writes a z-up world demo",
            "conversions": "Euler -> rotations (scipy), forward kinematics, units -> m (auto from rest height or units=), "
            "y-up -> z-up (+90 deg about x), Frame Time -> timestamps",
            "options": "units=auto|m|cm|mm|inch|in|cmu, up_axis=y|z, end_sites=False, license=None",
            "end_sites": "dropped by default; end_sites=True adds them as joints <parent>_End",
        }
