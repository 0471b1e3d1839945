"""Reader for ``hoi_npz``: the bring-your-own-data format for MANO-based hand-object captures.

One ``.npz`` (no pickles) per take; lengths in metres, in the capture's world frame (layout in
``docs/readers/hoi_npz.md``):

- ``fps`` () [Hz] > 0; ``up_axis`` () ``"x"`` / ``"y"`` / ``"z"``: the world axis that points up;
- per side (``left`` / ``right``) one of ``{side}_joints`` (T, 21, 3) in MANO joint order or
  ``{side}_mano_verts`` (T, 778, 3) posed MANO vertices (keypoints by :mod:`rwsdk_readers._mano_keypoints`,
  without the MANO model); optional ``{side}_valid`` (T,) bool (NaN allowed only where False),
  ``{side}_mano_pose`` (T, P), ``{side}_mano_betas`` (B,) (kept on the track), ``{side}_mano_trans``,
  ``{side}_mano_faces`` (read by nothing, allowed so that a dataset's own arrays can travel along);
- objects, optional: ``object_names`` (K,), ``object_poses`` (K, T, 4, 4) object -> world, ``object_meshes``
  (K,) mesh paths relative to the file, which must stay inside the file's folder.

At the boundary the world is turned to the SDK's z-up world (a proper rotation taking ``up_axis`` to +z), the
keypoints are reordered to MediaPipe order and ``wrist_pose`` is the rwsdk wrist frame built from them
(:func:`rwsdk.embodiments.hand.wrist.wrist_frames`). Any other key, shape, dtype or value is a FileFormatError
naming the key.
"""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk.core.object import ObjectTrack
from rwsdk.embodiments.hand.wrist import wrist_frames
from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import check_array_file
from rwsdk_readers._common import check_clock, check_options, license_beside
from rwsdk_readers._hoi_npz_layout import (
    HandArrays,
    archive_headers,
    check_hand_shape,
    frame_rate,
    hand_arrays,
    object_arrays,
    up_axis,
)
from rwsdk_readers._mano_keypoints import keypoints_from_mano_verts, mediapipe_from_mano_joints, palm_normals
from rwsdk_readers._npy_keypoints import NATIVE_HEADER_ENTRY

OPTIONS: Final = ("license",)
R_ZUP_FROM: Final = {
    "z": np.eye(3),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),  # +90 deg about x: y -> z
    "x": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),  # -90 deg about y: x -> z
}
"""up_axis -> the rotation (3, 3) from the file's world to the SDK's z-up world."""
_HAND_KEYS: Final = tuple(f"{s}_{f}.npy" for s in HAND_SIDES for f in ("joints", "mano_verts"))


class HoiNpzReader:
    """``rwsdk.readers`` plugin ``hoi_npz``: a MANO-based take (joints or vertices, objects) -> :class:`HOIDemo`."""

    name = "hoi_npz"

    def sniff(self, path: Path) -> bool:
        """A ``.npz`` (not rwsdk native) whose archive holds ``fps`` and a ``{side}_joints`` or ``{side}_mano_verts``."""
        try:
            path = Path(path)
            if not (path.is_file() and path.suffix.lower() == ".npz"):
                return False
            with zipfile.ZipFile(path) as z:
                names = set(z.namelist())
        except (OSError, zipfile.BadZipFile, ValueError):
            return False
        return NATIVE_HEADER_ENTRY not in names and "fps.npy" in names and any(k in names for k in _HAND_KEYS)

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read a take (see the module docstring). Options: ``license``, recorded when no LICENSE file sits beside it."""
        check_options(self.name, options, OPTIONS)
        path = Path(path)
        heads = archive_headers(path)
        if "fps" not in heads:
            raise FileFormatError(path, f"fps: missing (keys {sorted(heads)})")
        check_array_file(path)  # every member's claimed size within the limit, before numpy allocates
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in heads}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise FileFormatError(path, f"cannot read the arrays without pickles: {exc}") from None
        fps = frame_rate(path, data["fps"])
        up = up_axis(path, data.get("up_axis"))
        R = R_ZUP_FROM[up]
        sides: list[HandArrays] = []
        for side in HAND_SIDES:
            arrays = hand_arrays(path, side, data, sides[0] if sides else None)
            if arrays is not None:
                sides.append(arrays)
        if not sides:
            raise FileFormatError(path, "no hand: give left_joints / right_joints or left_mano_verts / right_mano_verts")
        T = len(sides[0].points)
        objects = object_arrays(path, data, T)
        t = np.arange(T) / fps
        clock = check_clock(path, t)
        hands = tuple(self._hand(path, a, t, R) for a in sides)
        observations = [note for a, h in zip(sides, hands) if (note := _mirrored(path, a, h, R)) is not None]
        tracks = ()
        if objects is not None:
            lift = np.eye(4)
            lift[:3, :3] = R
            tracks = tuple(
                ObjectTrack(name=n, timestamps=t, poses=lift @ objects.poses[k], mesh=objects.meshes[k])
                for k, n in enumerate(objects.names)
            )
        conversions = [
            f"world turned to z-up (up_axis {up!r}: " + ("identity)" if up == "z" else f"rotation {R.tolist()} applied)"),
            f"timestamps i / fps with fps={fps:g} from the file ({clock})",
        ] + [
            f"{a.side}: "
            + (
                "MANO joint order -> MediaPipe order"
                if a.form == "joints"
                else "21 keypoints from the 778 MANO vertices (fixed vertex regressor, tip vertices; no MANO model)"
            )
            + "; wrist_pose = rwsdk wrist frame from the keypoints"
            for a in sides
        ]
        provenance = {
            "dataset": f"hoi_npz take ({path.name})",
            "license": license_beside(path, options.get("license")),
            "quaternion_order_read": "none: positions and 4x4 poses only",
            "frame_read": f"the capture's world, {up}-up, metres",
            "demo_frame": "world, z-up",
            "conversions": conversions,
            "hand_forms": {a.side: a.form for a in sides},
            "observations": observations,
            "frames": T,
        }
        return HOIDemo(timestamps=t, hands=hands, objects=tracks, frame="world", provenance=provenance)

    @staticmethod
    def _hand(path: Path, a: HandArrays, t: NDArray[np.float64], R: NDArray[np.float64]) -> HandTrack:
        pts = np.where(a.valid[:, None, None], a.points, np.nan)
        kp = mediapipe_from_mano_joints(pts) if a.form == "joints" else keypoints_from_mano_verts(pts)
        check_hand_shape(path, f"{a.side}_{a.form}", kp, a.valid)
        kp = kp @ R.T
        wrist = wrist_frames(kp, a.side)
        return HandTrack(
            side=a.side,
            timestamps=t,
            keypoints=kp,
            valid=a.valid,
            wrist_pose=wrist,
            mano_pose=a.mano_pose,
            mano_betas=a.mano_betas,
        )

    def describe(self) -> dict[str, str]:
        return {
            "format": ".npz: fps, up_axis, {side}_joints (T,21,3) MANO order or {side}_mano_verts (T,778,3), "
            "optional {side}_valid, object_names/object_poses/object_meshes",
            "quaternion_order": "none read (positions and 4x4 poses)",
            "frame": "reads the capture's world (up_axis x, y or z); writes a z-up world demo",
            "conversions": "up_axis -> z-up rotation of hands and objects; MANO joint order -> MediaPipe order; "
            "MANO vertices -> 21 keypoints without the MANO model; wrist_pose from the keypoints",
            "options": "license=None",
        }


def _mirrored(path: Path, a: HandArrays, hand: HandTrack, R: NDArray[np.float64]) -> str | None:
    """A note (and a UserWarning) when a MANO mesh's palm faces away from the palm side of its wrist frame.

    The rwsdk wrist frame's x is the palm normal of a hand of the track's side; a mesh whose palm (its palmar
    vertices, by MANO topology) faces -x on most valid frames is the mirror image of such a hand: a mislabelled
    side or a reflected world. The data is kept as it is.
    """
    if a.form != "mano_verts" or not a.valid.any():
        return None
    n = palm_normals(a.points[a.valid]) @ R.T
    x = hand.wrist_pose[a.valid, :3, 0]
    facing = float(np.mean(np.einsum("tc,tc->t", n, x) < 0.0))
    if facing <= 0.5:
        return None
    note = (
        f"{a.side}_mano_verts: the mesh's palm faces away from the palm side of the {a.side} wrist frame on "
        f"{facing:.0%} of the valid frames: it is the mirror image of a {a.side} hand (side mislabelled, or the "
        "world is a reflection); kept as read"
    )
    warnings.warn(f"{path}: {note}", UserWarning, stacklevel=3)
    return note
