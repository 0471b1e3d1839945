"""Self-calibration of a generated hand: the wrist placement and length scale proposed from the model alone.

The rwsdk wrist frame (:mod:`rwsdk.embodiments.hand.wrist`) has z from the wrist towards the middle finger's base,
y across the finger bases towards the thumb side (right hand; the little-finger side on a left hand), x = y x z the
palm normal. On the robot at q = 0, in the palm frame:

- z: the mean direction of the non-thumb proximal phalanges at q = 0 (first joint -> next joint: the distal pads
  curl, the proximal phalanx of an open hand points along the palm);
- y: the line across the non-thumb finger bases (principal axis), oriented from the last finger to the index (the
  thumb's end), made orthogonal to z; with one non-thumb finger, from it towards the thumb;
- the three axes snap to the palm frame's own axes when within :data:`SNAP_DEG` of them (models draw the palm frame
  along the hand; what is left is the fingers' splay and curl at q = 0);
- x = y x z; the fingers' flexion (each finger's joints moved towards the larger part of their range) is measured
  along it as a check of the side: a right hand flexes towards +x;
- palm frame: of the palm link and the links rigidly attached above it, the one whose own axes the measured axes
  are nearest (the frame the model's designers drew along the hand);
- wrist point: one scaled human palm length (:data:`HUMAN_PALM`) along -z from the centre of the non-thumb finger
  bases, so that the scaled human knuckles land on the robot's (on the four first-party hands this is within 14 mm
  of the hand-tuned mounting faces and gives fingertip errors within 5 % of theirs, tests/test_hand_calibration.py);
- scale: robot mounting face (the palm geometry's proximal end) -> middle tip at q = 0 over the human wrist -> tip
  of the bundled real recording (:data:`HUMAN_PALM` + :data:`HUMAN_MIDDLE`), clipped to [0.8, 1.0]: longer robot
  fingers reach the human tips unscaled while a scale above 1 pushes the scaled human thumb out of the robot thumb's
  workspace (the Allegro: 1.22 gives 25 mm thumb error).

Every quantity goes into the generated README as evidence (:attr:`Calibration.evidence`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError
from rwsdk.templates.hand_scan import HandScan

HUMAN_PALM = 0.097
"""[m] human wrist -> middle-finger MCP: median over the 621 frames of the bundled MediaPipe recording (dex-retargeting,
MIT; tests/test_hand_calibration.py re-measures it)."""
HUMAN_MIDDLE = 0.093
"""[m] human middle finger MCP -> tip along its bones (median over the same frames)."""
SCALE_RANGE = (0.8, 1.0)
"""Proposed scales are clipped to this range (module docstring)."""
PHALANX_MIN = 0.005
"""[m] joints closer than this to a finger's first joint are the same knuckle (abduction + flexion axes)."""
SNAP_DEG = 12.0
"""Measured axes within this angle [deg] of the palm frame's own axes (a signed permutation) are snapped to them."""
FLEX_MIN = -0.3
"""Mean cosine between the fingers' flexion and the proposed palm normal below which the side is refused: the model
is the other hand (or the thumb was misread)."""


@dataclass(frozen=True)
class Calibration:
    """The proposal: the spec's ``palm`` frame, ``wrist_xyz`` (3,) [m] and ``wrist_rotation`` (3, 3) (columns: wrist
    x, y, z in the palm frame), ``scaling`` (human keypoints are multiplied by it), ``evidence`` (README lines saying
    what was measured) and ``flexion`` (mean cosine between the fingers' flexion and the palm normal x)."""

    palm: str
    wrist_xyz: NDArray[np.float64]
    wrist_rotation: NDArray[np.float64]
    scaling: float
    evidence: tuple[str, ...]
    flexion: float

    @property
    def wrist(self) -> NDArray[np.float64]:
        """(4, 4) ``T_palm_wrist``."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.wrist_rotation, self.wrist_xyz
        return T


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else v * 0.0


def _mm(v: NDArray[np.float64]) -> str:
    return "(" + ", ".join(f"{1000 * c:.1f}" for c in v) + ") mm"


def _flex_direction(scan: HandScan, finger: str, tip: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) tip velocity (pose frame) when the finger's joints move from 0 towards the larger part of their ranges."""
    d = np.zeros(3)
    for j in scan.chain(finger):
        lo, hi = float(j.lower or 0.0), float(j.upper or 0.0)
        s = np.sign(lo + hi) if lo <= 0.0 <= hi else np.sign(0.5 * (lo + hi))
        d += s * np.cross(j.axis, tip - j.anchor)
    return _unit(d)


def _snap(R: NDArray[np.float64]) -> tuple[NDArray[np.float64], float | None]:
    """``R`` snapped to the nearest signed permutation (a rotation made of the palm axes) when within :data:`SNAP_DEG`."""
    S = np.zeros((3, 3))
    for c in range(3):
        i = int(np.argmax(np.abs(R[:, c])))
        S[i, c] = np.sign(R[i, c])
    if sorted(np.abs(S).argmax(axis=0).tolist()) != [0, 1, 2] or np.linalg.det(S) < 0.5:
        return R, None
    angle = _angle(S, R)
    return (S, angle) if angle <= SNAP_DEG else (R, None)


def _rigid_ancestors(scan: HandScan) -> list[str]:
    """The palm and the named links above it attached to it without a joint (candidate palm frames), deepest first."""
    tree, out, lk = scan.tree, [scan.palm], scan.palm
    while not tree.moved_by(lk) and tree.parent[lk] is not None:
        lk = tree.parent[lk] or lk
        if not (tree.format == "mjcf" and lk.startswith("body") and lk[4:].isdigit()):
            out.append(lk)
    return out


def _angle(A: NDArray[np.float64], B: NDArray[np.float64]) -> float:
    """[deg] the angle of the rotation between rotation matrices ``A`` and ``B``."""
    return float(np.degrees(np.arccos(np.clip((np.trace(A.T @ B) - 1.0) / 2.0, -1.0, 1.0))))


def calibrate(scan: HandScan, side: str) -> Calibration:
    """The palm frame, wrist placement and scale of ``scan``'s hand modelled as ``side`` (module docstring).

    Raises:
        ValidationError: the fingers flex away from the palm normal the side implies (the model is the other side).
    """
    tree = scan.tree
    # 1. the hand's axes, measured in the tree's pose frame
    base = {f: scan.chain(f)[0].anchor if scan.chain(f) else tree.pose[scan.palm][:3, 3] for f in scan.tips}
    tip = {f: (tree.pose[pt.frame] @ np.append(pt.xyz, 1.0))[:3] for f, pt in scan.points.items()}
    fingers = [f for f in scan.tips if f != "thumb"] or ["thumb"]
    prox = {f: _proximal(scan, f, tip[f]) for f in fingers}
    z = _unit(np.mean([_unit(prox[f] - base[f]) for f in fingers], axis=0))
    spread = max(_angle_v(prox[f] - base[f], z) for f in fingers)
    if len(fingers) >= 2:
        B = np.array([base[f] for f in fingers])
        t = np.linalg.svd(B - B.mean(axis=0))[2][0]
        t = t if (base[fingers[0]] - base[fingers[-1]]) @ t >= 0 else -t
        how = f"principal axis of the {len(fingers)} non-thumb bases, from {fingers[-1]} to {fingers[0]}"
    else:
        t = np.mean([base["thumb"], tip["thumb"]], axis=0) - base[fingers[0]] if "thumb" in scan.tips else np.cross(z, [1, 0, 0])
        how = f"from the {fingers[0]} base towards the thumb"
    t = _unit(t - (t @ z) * z)
    y = t if side == "right" else -t
    R_w = np.column_stack([np.cross(y, z), y, z])
    flex = [_flex_direction(scan, f, tip[f]) @ R_w[:, 0] for f in fingers if scan.chain(f)]
    flexion = float(np.mean(flex)) if flex else 0.0
    if flexion < FLEX_MIN:
        other = "left" if side == "right" else "right"
        raise ValidationError(
            "rwsdk new embodiment --side", f"the side the model is (fingers flex along -x for a {side} hand: a {other} hand?)",
            f"{side} (mean flexion cosine {flexion:.2f}; or give --fingertips if the thumb was misread)",
        )  # fmt: skip
    # 2. the palm frame: of the palm and the links rigid with it, the one whose axes the hand's axes are nearest
    cands = _rigid_ancestors(scan)
    residual = {c: _snap(tree.pose[c][:3, :3].T @ R_w) for c in cands}
    snapped = [c for c in cands if residual[c][1] is not None]
    palm = min(snapped, key=lambda c: (residual[c][1] or 0.0) + 0.5 * cands.index(c)) if snapped else scan.palm
    P = np.linalg.inv(tree.pose[palm])
    R, snap = residual[palm]
    y, z = R[:, 1], R[:, 2]

    def inpalm(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return P[:3, :3] @ p + P[:3, 3]

    base, tip = {f: inpalm(v) for f, v in base.items()}, {f: inpalm(v) for f, v in tip.items()}
    ev = [f"Palm frame `{palm}`" + (f" (of {', '.join(f'`{c}`' for c in cands)}, the links rigid with the palm, the one whose"
          " axes the hand's axes are nearest)" if len(cands) > 1 else "") + ".",
          f"Finger bases (first joint, palm frame): {', '.join(f'{f} {_mm(base[f])}' for f in scan.tips)}.",
          f"Fingertips at q = 0 (palm frame): {', '.join(f'{f} {_mm(tip[f])}' for f in scan.tips)}.",
          f"z (towards the middle finger): mean direction of the proximal phalanges (first joint -> next joint) of"
          f" {', '.join(fingers)} (they deviate from it by at most {spread:.1f} deg).",
          f"y ({'thumb' if side == 'right' else 'little-finger'} side): {how}."]  # fmt: skip
    if "thumb" in scan.tips and len(fingers) >= 2:
        c = np.mean([base[f] for f in fingers], axis=0)
        at = float((np.mean([base["thumb"], tip["thumb"]], axis=0) - c) @ (y if side == "right" else -y))
        where = "on the index side" if at >= 0 else "on the far side (check the fingers)"
        ev.append(f"The thumb lies {1000 * abs(at):.1f} mm {where} of the finger bases.")
    if snap is not None:
        ev.append(f"The measured axes are {snap:.1f} deg from the palm frame's own axes: snapped to them (a model's palm frame"
                  f" is drawn along the hand; the residual is the fingers' splay and curl at q = 0).")  # fmt: skip
    ev.append(f"x (palm normal) = y x z; the fingers flex along it with mean cosine {flexion:.2f}"
              f" ({'consistent with a ' + side + ' hand' if flexion > 0.3 else 'weakly: check the side'}).")  # fmt: skip
    ev.append(f"wrist_rotation (columns x, y, z in `{palm}`) = {np.round(R, 4).tolist()}.")
    # 3. length scale and wrist point
    mid = base["middle"] if "middle" in base else np.mean([base[f] for f in fingers], axis=0)
    tip_mid = tip["middle"] if "middle" in tip else np.mean([tip[f] for f in fingers], axis=0)
    finger_len = float(np.linalg.norm(tip_mid - mid))
    pts = np.vstack([tree.in_link(lk, tree.geometry(lk), palm) for lk in tree.rigid_with(palm)] + [np.zeros((0, 3))])
    L_geo = float(((mid - pts) @ z).max()) if len(pts) else float("nan")
    if np.isfinite(L_geo) and L_geo > 0.2 * HUMAN_PALM:
        robot_len = finger_len + L_geo
        how_len = f"mounting face (palm geometry's proximal end, {1000 * L_geo:.1f} mm below the middle base) -> middle tip"
    else:
        robot_len = finger_len * (HUMAN_PALM + HUMAN_MIDDLE) / HUMAN_MIDDLE
        how_len = "middle base -> tip (the palm has no usable geometry) times the human hand / finger ratio"
    ratio = robot_len / (HUMAN_PALM + HUMAN_MIDDLE)
    scaling = float(np.clip(round(ratio, 2), *SCALE_RANGE))
    c = np.mean([base[f] for f in fingers], axis=0)
    knuckles = c + ((mid - c) @ z) * z  # the bases' centre, at the middle base's height along z
    wrist = knuckles - scaling * HUMAN_PALM * z
    ev.append(f"Scale {scaling:g}: robot {how_len} {1000 * robot_len:.1f} mm at q = 0 vs the human wrist -> middle tip"
              f" {1000 * (HUMAN_PALM + HUMAN_MIDDLE):.0f} mm (ratio {ratio:.2f}, clipped to {list(SCALE_RANGE)}).")  # fmt: skip
    ev.append(f"wrist_xyz {_mm(wrist)}: the scaled human palm ({1000 * scaling * HUMAN_PALM:.1f} mm) along -z from the centre of"
              f" the {', '.join(fingers)} bases {_mm(knuckles)}, so the scaled human knuckles land on the robot's.")  # fmt: skip
    return Calibration(palm, wrist, R, scaling, tuple(ev), flexion)


def _proximal(scan: HandScan, finger: str, tip: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) the first joint anchor of ``finger``'s chain at least :data:`PHALANX_MIN` beyond its base (else the tip)."""
    chain = scan.chain(finger)
    nxt = [j.anchor for j in chain[1:] if np.linalg.norm(j.anchor - chain[0].anchor) >= PHALANX_MIN]
    return nxt[0] if nxt else tip


def _angle_v(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return float(np.degrees(np.arccos(np.clip(_unit(a) @ _unit(b), -1.0, 1.0))))
