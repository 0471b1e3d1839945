"""Contact-aware retargeting on a real grasp: the bundled TACO take (a right hand holds a roller), five hands.

Every number is measured here independently of the solver: robot fingertips by Pinocchio FK (``emb.points``) placed
by the trajectory's palm poses, distances by ``trimesh.proximity.closest_point`` (exact, sign from the face normal),
the human contact set by the documented hysteresis written out in hands_testlib (not imported from rwsdk).
"""

from __future__ import annotations

from importlib.resources import files

import numpy as np
import pytest

from hands_testlib import contact_hysteresis, embodiment

trimesh = pytest.importorskip("trimesh")
TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"
HANDS = ("allegro-right", "shadow-right", "inspire-right", "ability-right", "dex3-right")


@pytest.fixture(scope="module")
def demo():
    import rwsdk
    from rwsdk.embodiments.hand.reflect import reflected

    pytest.importorskip("rwsdk_readers")
    with pytest.warns(UserWarning, match="mirror image of a right hand"):  # the reader's handedness note
        raw = rwsdk.load_demo(str(TAKE))
    return raw, reflected(raw)


def _signed(mesh, poses, points) -> np.ndarray:
    """(T, F) signed distance [m] (> 0 outside) of demo-frame points (T, F, 3) to the mesh posed by ``poses``."""
    inv = np.linalg.inv(poses)
    local = np.einsum("tij,tkj->tki", inv[:, :3, :3], points) + inv[:, None, :3, 3]
    flat = local.reshape(-1, 3)
    c, d, tri = trimesh.proximity.closest_point(mesh, flat)
    side = np.einsum("ij,ij->i", flat - c, mesh.face_normals[tri])
    return np.where(side < 0, -d, d).reshape(points.shape[:2])


def _robot_gaps(emb, traj, demo, points: list[int] | None = None) -> np.ndarray:
    """(T, F) [m] robot fingertip (or ``points``') sphere to the roller: centre distance minus radius (< 0: inside)."""
    which = emb.tip_indices if points is None else points
    local = emb.points(np.asarray(traj.q))[:, which]
    ee = np.asarray(traj.ee_poses)
    tips = np.einsum("tij,tkj->tki", ee[:, :3, :3], local) + ee[:, None, :3, 3]
    radii = np.array([emb.side_spec.points[i].radius for i in which])
    obj = demo.objects[0]
    return _signed(obj.load_mesh(), obj.poses, tips) - radii


def test_reflection_makes_the_mirrored_take_a_right_hand_and_keeps_every_distance(demo) -> None:
    from rwsdk.embodiments.hand.wrist import in_wrist_frame, wrist_frames

    raw, ref = demo
    tips = [4, 8, 12, 16, 20]
    for d, sign in ((raw, -1.0), (ref, 1.0)):  # fingertips curl to the palm side (+x of the right wrist frame)?
        kp = d.hands[0].keypoints
        curl = in_wrist_frame(kp, wrist_frames(kp, "right"))[:, tips, 0]
        assert sign * np.median(curl) > 0.01, np.median(curl)
    g_raw = _signed(raw.objects[0].load_mesh(), raw.objects[0].poses, raw.hands[0].keypoints[:, tips])
    g_ref = _signed(ref.objects[0].load_mesh(), ref.objects[0].poses, ref.hands[0].keypoints[:, tips])
    np.testing.assert_allclose(g_ref, g_raw, atol=1e-5)  # an isometry: contacts and depths unchanged


@pytest.mark.parametrize("name", HANDS)
def test_contact_tips_stay_on_the_roller_and_out_of_it(demo, name: str) -> None:
    emb = embodiment(name)
    _, d = demo
    sd = emb.side_spec
    human = d.hands[0].keypoints[:, [sd.points[i].keypoint for i in emb.tip_indices]]
    mask = contact_hysteresis(_signed(d.objects[0].load_mesh(), d.objects[0].poses, human))
    assert 90 <= mask.any(axis=1).sum() <= 110  # the hold: frames ~19-117 of 135
    plain = emb.retarget(d, objective="vector", contact=False)
    kept = emb.retarget(d, objective="vector", contact=True)
    g_plain, g_kept = _robot_gaps(emb, plain, d), _robot_gaps(emb, kept, d)
    # without the term the robot hand misses the roller or enters it; with it every contact tip is on the surface
    assert max(float(g_plain[mask].max()), -float(g_plain.min())) > 0.005
    assert float(g_kept[mask].max()) <= 0.005, float(g_kept[mask].max())
    assert -float(g_kept.min()) <= 0.002, -float(g_kept.min())  # penetration, every tip, every frame
    links = [i for i in range(len(sd.points)) if i not in emb.tip_indices]  # the intermediate finger points
    if links:  # (half-spaces on the tips alone left them 9-14 mm inside the roller on all five hands)
        assert -float(_robot_gaps(emb, kept, d, links).min()) <= 0.002
    m = kept.metadata["hand_metrics"]
    assert abs(m["contact_tips"] - int(mask.sum())) <= 0.02 * mask.sum()  # the solver's surface query vs trimesh's
    assert abs(m["object_penetration_max_m"] - max(0.0, -float(g_kept.min()))) < 2e-4
    assert m["tip_surface_max_m"] <= 0.005 and m["palm_offset_max_m"] <= np.sqrt(3) * 0.04 + 1e-9
    np.testing.assert_array_equal(kept.q.shape, plain.q.shape)
    assert kept.converged.sum() >= 0.9 * plain.converged.sum()  # the stiffer problem still converges (max_iter 100)
    fingers = [sd.points[i].finger for i in emb.tip_indices]
    assert list(m["contact_runs"]) == fingers
    assert sum(b - a for f in fingers for a, b in m["contact_runs"][f]) == m["contact_tips"]
    for j, f in enumerate(fingers):  # the runs are the hold's, as the human's own contact says (within 3 frames)
        if mask[:, j].any():
            first, last = np.flatnonzero(mask[:, j])[[0, -1]]
            assert abs(m["contact_runs"][f][0][0] - first) <= 3 and abs(m["contact_runs"][f][-1][1] - 1 - last) <= 3
