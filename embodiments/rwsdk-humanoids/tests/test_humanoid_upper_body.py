"""Upper-body-only demos: wrists from a real HOT3D hands+objects take (no body track), robot standing."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.embodiments.humanoid.model import configurations, frame_positions

from humanoid_helpers import HUMANOIDS, REPO, embodiment

HOT3D = REPO / "tests" / "data" / "hot3d" / "P0003_c701bd11"


@pytest.fixture(scope="module")
def hot3d() -> rwsdk.HOIDemo:
    if not HOT3D.is_dir():
        pytest.skip(f"the HOT3D sample is missing: {HOT3D}")
    return rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0]


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_wrists_follow_the_hands_and_feet_stay(rid: str, hot3d: rwsdk.HOIDemo) -> None:
    emb = embodiment(rid)
    assert hot3d.body is None
    traj = emb.retarget(hot3d, floor_z=-0.9)
    assert traj.metadata["mode"] == "upper_body"
    hm = emb.model
    qs = configurations(hm, traj.q)
    names = [p.human for p in emb.spec.body_map]
    err = []
    for h in hot3d.hands:
        k = names.index(f"{h.side}_wrist")
        reached = np.stack([frame_positions(hm, q, [hm.point_ids[k]])[0] for q in qs])
        v = np.asarray(h.valid, bool)
        err.append(np.linalg.norm(reached[v] - h.wrist_pose[v, :3, 3], axis=1))
    err = np.concatenate(err)
    # H1's 4-DoF arms cannot reach every wrist position; Talos's spec damps the LM steps (damping 1.0), which
    # stops its 6 iterations a little short on the static wrist targets (9.5 mm undamped)
    assert np.median(err) < {"h1": 0.08, "talos": 0.012}.get(rid, 0.01)
    corners = np.stack([frame_positions(hm, q, hm.corner_ids) for q in qs])
    assert corners[..., 2].min() > -0.9 - 0.002  # on the declared floor, not in it
    assert np.ptp(corners[..., :2], axis=0).max() < 0.002  # the feet do not move
    m = traj.metadata["humanoid_metrics"]
    assert m["max_ground_penetration_m"] < 0.002 and m["foot_sliding_max_m"] < 0.002


def test_demo_without_body_or_hands_is_rejected() -> None:
    from rwsdk.embodiments.humanoid.upper_body import upper_body_targets
    from rwsdk.errors import ValidationError

    emb = embodiment("g1")
    demo = rwsdk.HOIDemo(timestamps=np.arange(3) / 30.0, frame="canonical", T_canonical_world=np.eye(4))
    with pytest.raises(ValidationError, match="hand track"):
        upper_body_targets(emb.spec, emb.model, demo)
