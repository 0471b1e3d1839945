"""Round trip: robot FK -> synthetic keypoints -> retarget -> FK reproduces the keypoints."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk.embodiments.humanoid.model import configurations, frame_positions

from humanoid_helpers import HUMANOIDS, embodiment


def _motion(emb, rng: np.random.Generator, n: int = 90) -> np.ndarray:
    """(n, nq) a standing robot waving its arms, turning its waist and swaying: joints within limits,
    legs at the standing posture, the base moving smoothly (feet planted: they are the contact)."""
    hm = emb.model
    t = np.linspace(0.0, 1.5, n)[:, None]
    q = np.tile(hm.q_home, (n, 1))
    upper = [i for i, name in enumerate(hm.joints) if any(k in name for k in ("shoulder", "elbow", "arm", "waist", "torso"))]
    amp = rng.uniform(0.2, 0.5, len(upper)) * np.sign(rng.standard_normal(len(upper)))
    phase = rng.uniform(0, 2 * np.pi, len(upper))
    mid = 0.5 * (hm.lower[upper] + hm.upper[upper])
    centre = hm.q_home[7:][upper] + 0.3 * (mid - hm.q_home[7:][upper])
    q[:, 7:][:, upper] = np.clip(centre + amp * np.sin(2 * np.pi * 0.6 * t + phase), hm.lower[upper], hm.upper[upper])
    return q


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_fk_retarget_fk(rid: str) -> None:
    emb = embodiment(rid)
    hm = emb.model
    rng = np.random.default_rng(7)
    q_true = _motion(emb, rng)
    # put the standing robot's soles on the floor of the canonical frame
    q_true[:, 2] -= frame_positions(hm, hm.q_home, hm.corner_ids)[:, 2].min()
    kp = np.stack([frame_positions(hm, q, hm.point_ids) for q in q_true])  # (T, K, 3): the robot as the "human"
    ts = np.arange(len(kp)) / 60.0
    traj = emb.retarget_keypoints(kp, ts)
    scales = traj.metadata["scales"]
    assert scales["leg"] == pytest.approx(1.0, abs=0.03)
    for name in ("left_elbow", "right_wrist", "left_knee"):
        assert scales[name] == pytest.approx(1.0, abs=0.03)
    assert np.array(traj.metadata["contact"]).all()  # the feet never move: always in contact
    q_back = configurations(hm, traj.q)
    kp_back = np.stack([frame_positions(hm, q, hm.point_ids) for q in q_back])
    active = np.array([p.weight > 0 for p in emb.spec.body_map])
    err = np.linalg.norm(kp_back - kp, axis=-1)[:, active]
    assert err.mean() < 0.02 and err.max() < 0.08, (err.mean(), err.max())
    arms = [i for i, p in enumerate(emb.spec.body_map) if p.human.endswith(("wrist", "elbow")) and active[i]]
    assert np.linalg.norm(kp_back - kp, axis=-1)[:, arms].mean() < 0.02
    np.testing.assert_allclose(traj.metadata["humanoid_metrics"]["keypoint_error_mean_m"], traj.pos_residual.mean())


def test_configurations_invert_base_columns() -> None:
    from rwsdk.embodiments.humanoid.model import base_columns

    hm = embodiment("h1").model  # the MJCF root body is 1.1 m below the reported pelvis frame
    rng = np.random.default_rng(3)
    qs = np.tile(hm.q_home, (5, 1))
    qs[:, :3] = rng.normal(size=(5, 3))
    quat = rng.normal(size=(5, 4))
    qs[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    cols = np.hstack([qs[:, 7:], base_columns(hm, qs)])
    back = configurations(hm, cols)
    np.testing.assert_allclose(back[:, :3], qs[:, :3], atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(back[:, 3:7] * qs[:, 3:7], axis=1)), 1.0, atol=1e-12)
    pelvis = frame_positions(hm, qs[0], [hm.base_id])[0]
    np.testing.assert_allclose(cols[0, -7:-4], pelvis, atol=1e-12)
