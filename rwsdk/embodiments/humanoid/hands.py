"""Finger joints of a humanoid from its hand embodiments (the spec's ``[hands]`` table).

The body is solved first (wrists included) with the hand joints held at the standing posture; then, per
side named in ``[hands]``, the hand embodiment of the referenced hand directory (``"rwsdk_hands:dex3"``, built
from the same joints) retargets that side's hand track of the demo with its wrist fixed: the finger shape in the human
wrist frame, within the hand's joint limits. Its joint columns replace the humanoid's hand columns (mimic
joints expanded). A side without a hand track
with complete keypoints keeps its hand columns at the standing posture. The hand joints move no body-map
point, so the body metrics do not change; the self-collision flags are recomputed on the final joints.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.hand.embodiment import HandEmbodiment
from rwsdk.embodiments.humanoid.model import HumanoidModel
from rwsdk.embodiments.humanoid.spec import HumanoidSpec
from rwsdk.embodiments.reference import resolve_reference
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError, ValidationError


@dataclass(frozen=True)
class HandColumns:
    """One side's hand embodiment and where its model joints sit among the humanoid's actuated joints.

    Attributes:
        side: ``left`` / ``right``; embodiment: the hand plugin (``<id>-<side>``).
        columns: (J,) humanoid actuated-joint indices of the hand model's joints (``kinematics.joint_names``).
    """

    side: str
    embodiment: Any
    columns: NDArray[np.int64]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.embodiment.kinematics.joint_names)


def resolve_hands(spec: HumanoidSpec, hm: HumanoidModel) -> dict[str, HandColumns]:
    """The hand embodiment of every side in ``spec.hands``, checked against the humanoid model.

    Raises:
        FileFormatError: (naming ``[hands].<side>`` of the spec file) the reference names no installed hand directory,
            it is not a hand, one of its joints is not a humanoid joint, or its limits exceed the humanoid's.
    """
    out = {}
    for side, hid in spec.hands.items():
        directory = resolve_reference(hid, spec.spec_path, f"[hands].{side}")
        hand_spec = load_spec(directory)
        if hand_spec.kind != "hand":
            raise FileFormatError(
                spec.spec_path, f"[hands].{side} = {hid!r}: {directory} is not a hand (kind {hand_spec.kind!r})"
            )
        if side not in hand_spec.sides:
            raise FileFormatError(
                spec.spec_path, f"[hands].{side} = {hid!r}: the hand has no {side} side ({sorted(hand_spec.sides)})"
            )
        emb = HandEmbodiment(hand_spec, side)
        name = emb.name
        k = emb.kinematics
        missing = [j for j in k.joint_names if j not in hm.joints]
        if missing:
            raise FileFormatError(
                spec.spec_path, f"[hands].{side} = {hid!r}: joints {missing} of {name} are not joints of the model"
            )
        cols = np.array([hm.joints.index(j) for j in k.joint_names], dtype=np.int64)
        lo, hi = np.asarray(k.model.lowerPositionLimit, float), np.asarray(k.model.upperPositionLimit, float)
        if (lo < hm.lower[cols] - 1e-9).any() or (hi > hm.upper[cols] + 1e-9).any():
            raise FileFormatError(spec.spec_path, f"[hands].{side} = {hid!r}: joint limits of {name} exceed the model's")
        out[side] = HandColumns(side, emb, cols)
    return out


def pinned_hands(hm: HumanoidModel, hands: dict[str, HandColumns]) -> HumanoidModel:
    """``hm`` with the hand columns' bounds pinned to the standing posture (the model the body solve uses)."""
    cols = np.concatenate([hc.columns for hc in hands.values()])
    lower, upper = hm.lower.copy(), hm.upper.copy()
    lower[cols] = upper[cols] = hm.q_home[7:][cols]
    return dataclasses.replace(hm, lower=lower, upper=upper)


def _track(demo: HOIDemo | None, side: str):
    """The demo's hand track of ``side`` with at least one frame of complete keypoints, or None."""
    if demo is None:
        return None
    return next((h for h in demo.hands if h.side == side and np.asarray(h.complete).any()), None)


def fill_hands(
    traj: RobotTrajectory, hands: dict[str, HandColumns], hm: HumanoidModel, demo: HOIDemo | None, objective: str = "vector"
) -> tuple[RobotTrajectory, dict[str, Any]]:
    """``traj`` with its hand columns from the hand retargeting (or the standing posture), and per-side metadata.

    Args:
        traj: the body solve; its first ``hm.dof`` q columns are the actuated joints.
        demo: the demo ``traj`` was solved from (None: no hand tracks); a hand track must have the
            trajectory's frames (same count, timestamps within 1 us).
        objective: the hand retargeting objective (``"vector"``, ``"position"``, ``"dexpilot"``).

    Returns:
        The new trajectory and ``{side: {"embodiment", "columns", "source", ...}}``: ``source`` is
        ``"hand_retarget"`` (then also ``objective``, ``hand_metrics`` and the per-frame mean fingertip
        error ``fingertip_residual_m`` (T,) [m], None on invalid frames) or ``"standing_posture"``.

    Raises:
        ValidationError: ``objective`` is not one of the hand embodiments' objectives, or a hand track's frames
            differ from the trajectory's.
    """
    for hc in hands.values():
        known = hc.embodiment.info()["objectives"]
        if objective not in known:
            raise ValidationError("hand_objective", f"one of {', '.join(known)} ({hc.embodiment.name})", repr(objective))
    q = traj.q.copy()
    home = hm.q_home[7:]
    meta: dict[str, Any] = {}
    for side, hc in hands.items():
        cols = [traj.joint_names[c] for c in hc.columns]
        track = _track(demo, side)
        if track is None:
            q[:, hc.columns] = home[hc.columns]
            meta[side] = {"embodiment": hc.embodiment.name, "columns": cols, "source": "standing_posture"}
            continue
        ts = np.asarray(track.timestamps, float)
        if ts.shape != traj.timestamps.shape or np.abs(ts - traj.timestamps).max() > 1e-6:
            raise ValidationError(
                f"demo.hands[{side}].timestamps", f"the trajectory's {traj.num_frames} frames", f"{len(ts)} other frames"
            )
        one = dataclasses.replace(demo, hands=(track,))
        ht = hc.embodiment.retarget(one, hand=side, objective=objective, wrist="fixed")
        q[:, hc.columns] = hc.embodiment.kinematics.full(ht.q)
        residual = [None if not np.isfinite(r) else float(r) for r in ht.pos_residual]
        meta[side] = {
            "embodiment": hc.embodiment.name, "columns": cols, "source": "hand_retarget", "objective": objective,
            "hand_columns": list(ht.joint_names), "hand_metrics": ht.metadata["hand_metrics"],
            "fingertip_residual_m": residual,
        }  # fmt: skip
    return dataclasses.replace(traj, q=q), meta
