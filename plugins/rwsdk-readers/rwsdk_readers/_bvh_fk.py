"""Forward kinematics of a parsed BVH skeleton, vectorised over frames, and unit / axis choices.

BVH conventions applied (those of the format's common writers and importers):

- A joint's local transform is ``Trans(OFFSET + position channels) * Rot``; ``Rot`` composes the
  rotation channels in the order listed, each about the joint's current (intrinsic) axis, so
  ``Zrotation Yrotation Xrotation`` is ``Rz(z) @ Ry(y) @ Rx(x)``. Angles are degrees.
- Position channels may sit on any joint (6-channel non-root joints included); they add to OFFSET
  whatever their place among the rotation channels.
- World pose of a joint = world pose of its parent @ its local transform.

The loop runs over joints (tens), never over frames: every step is a batched (T, 3, 3) product.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from rwsdk.errors import ValidationError
from rwsdk_readers._bvh_parse import BvhFile

# exact rotation taking y-up coordinates to z-up: +90 deg about x, (x, y, z) -> (x, -z, y)
R_ZUP_FROM_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

UNIT_SCALES: dict[str, float] = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "in": 0.0254,
    # CMU ASF length unit ("length 0.45" in the ASF header: 1 unit = 1/0.45 inch); the CMU BVH
    # conversions (e.g. 131_01.bvh) keep it.
    "cmu": 0.0254 / 0.45,
}
AUTO_CANDIDATES = ("m", "cm", "mm", "inch", "cmu")
HUMAN_HEIGHT_RANGE_M = (1.2, 2.3)
"""Rest-pose heights [m] that ``units="auto"`` accepts as a standing adult; the candidate units'
ratios (>= 2.2) exceed this range's ratio (1.9), so at most one unit can match."""


def local_rotations(bvh: BvhFile) -> list[NDArray[np.float64]]:
    """Per joint, (T, 3, 3) local rotation matrices from its rotation channels (identity if none)."""
    T = len(bvh.motion)
    out = []
    for chans, cols in zip(bvh.channels, bvh.channel_slices()):
        rot = Rotation.identity(T)
        for k, ch in enumerate(chans):
            if ch.endswith("rotation"):
                rot = rot * Rotation.from_euler(ch[0], bvh.motion[:, cols][:, k : k + 1], degrees=True)
        out.append(rot.as_matrix())
    return out


def local_translations(bvh: BvhFile) -> list[NDArray[np.float64]]:
    """Per joint, (T, 3) local translation: OFFSET plus its position channels [file units]."""
    out = []
    for offset, chans, cols in zip(bvh.offsets, bvh.channels, bvh.channel_slices()):
        t = np.broadcast_to(offset, (len(bvh.motion), 3)).copy()
        for k, ch in enumerate(chans):
            if ch.endswith("position"):
                t[:, "XYZ".index(ch[0])] += bvh.motion[:, cols][:, k]
        out.append(t)
    return out


def forward_kinematics(bvh: BvhFile) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World rotations (T, J, 3, 3) and positions (T, J, 3) [file units, file axes] of every joint."""
    R_loc, t_loc = local_rotations(bvh), local_translations(bvh)
    T, J = len(bvh.motion), len(bvh.names)
    R = np.empty((T, J, 3, 3))
    p = np.empty((T, J, 3))
    for j, parent in enumerate(bvh.parents):
        if parent < 0:
            R[:, j], p[:, j] = R_loc[j], t_loc[j]
        else:
            R[:, j] = R[:, parent] @ R_loc[j]
            p[:, j] = p[:, parent] + np.einsum("tij,tj->ti", R[:, parent], t_loc[j])
    return R, p


def end_site_positions(bvh: BvhFile, R: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, E, 3) world positions of the End Sites given the joints' world poses."""
    if not bvh.end_sites:
        return np.zeros((len(p), 0, 3))
    parents = [j for j, _ in bvh.end_sites]
    offsets = np.array([o for _, o in bvh.end_sites])
    return p[:, parents] + np.einsum("teij,ej->tei", R[:, parents], offsets)


def rest_positions(bvh: BvhFile) -> NDArray[np.float64]:
    """(J + E, 3) joint then End Site positions with every channel at zero [file units]."""
    pos = np.zeros((len(bvh.names), 3))
    for j, parent in enumerate(bvh.parents):
        pos[j] = bvh.offsets[j] + (pos[parent] if parent >= 0 else 0.0)
    ends = [pos[j] + o for j, o in bvh.end_sites]
    return np.vstack([pos, *ends]) if ends else pos


def choose_units(units: str, height: float) -> tuple[str, float, str]:
    """(unit name, metres per file unit, reason) for a ``units`` option; ``height`` is the rest-pose
    extent along the up axis [file units]. ``"auto"`` accepts the one candidate giving a human height."""
    key = units.lower()
    if key != "auto":
        if key not in UNIT_SCALES:
            raise ValidationError("bvh reader option units", "one of auto, " + ", ".join(UNIT_SCALES), repr(units))
        return key, UNIT_SCALES[key], f"units={units!r} given"
    lo, hi = HUMAN_HEIGHT_RANGE_M
    fits = [u for u in AUTO_CANDIDATES if lo <= height * UNIT_SCALES[u] <= hi]
    tried = ", ".join(f"{u}: {height * UNIT_SCALES[u]:.3g} m" for u in AUTO_CANDIDATES)
    if len(fits) != 1:
        raise ValidationError(
            "bvh reader option units",
            f"a unit making the rest-pose height ({height:.4g} file units) a human {lo}-{hi} m",
            f"{len(fits)} candidates ({tried}); pass units='m', 'cm', 'mm', 'inch' or 'cmu'",
        )
    u = fits[0]
    return (
        u,
        UNIT_SCALES[u],
        f"auto: rest-pose height {height:.4g} file units -> {height * UNIT_SCALES[u]:.3f} m with {u!r} ({tried})",
    )
