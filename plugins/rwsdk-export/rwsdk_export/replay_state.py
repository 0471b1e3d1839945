"""What the simulated replay observed on each frame: the joint state the robot reached and the cameras' poses.

:class:`ReplayRecorder` is an ``on_frame(k)`` hook for :meth:`rwsdk_mujoco.MujocoSimulator.replay` (the public hook
that runs after each trajectory frame with the scene in ``simulator.last_scene``). It reads MuJoCo's ``qpos`` /
``qvel`` of each trajectory column and the pose of each camera, so an exporter can write the simulated state as the
observation and the planned trajectory as the action (:attr:`rwsdk_export.Episode.replay_state`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

# MuJoCo cameras look along -z with y up; the exported extrinsics use OpenCV's axes (x right, y down, z forward)
MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])
STATE_KEYS = ("q", "qd")


class ReplayRecorder:
    """Records, after each replayed frame, the simulated q / qd of every trajectory column and each camera's pose.

    Args:
        simulator: the MuJoCo simulator plugin whose ``replay`` is given ``on_frame=recorder``.
        num_columns: the trajectory's joint columns (n).
        cameras: camera names to record (those the replay renders); each must exist in the scene.
        width, height: the rendered image size [px] the intrinsics are for.

    After the replay, :meth:`arrays` gives ``q`` and ``qd`` (T, n) [rad, m / rad/s, m/s] (NaN in a column the scene
    does not simulate) and per camera ``camera/<name>/intrinsics`` (3, 3) [px] and ``camera/<name>/pose`` (T, 4, 4),
    the camera in the replay's (canonical) frame with OpenCV axes.
    """

    def __init__(self, simulator: Any, num_columns: int, cameras: tuple[str, ...] = (), width: int = 0, height: int = 0):
        self.simulator = simulator
        self.num_columns = int(num_columns)
        self.cameras = tuple(cameras)
        self.size = (int(width), int(height))
        self._q: list[NDArray[np.float64]] = []
        self._qd: list[NDArray[np.float64]] = []
        self._poses: dict[str, list[NDArray[np.float64]]] = {c: [] for c in self.cameras}
        self._intrinsics: dict[str, NDArray[np.float64]] = {}
        self._dofs: dict[int, int] | None = None

    def __call__(self, k: int) -> None:
        sc = self.simulator.last_scene
        m, d = sc.model, sc.data
        if self._dofs is None:
            self._dofs = self._dof_of_column(sc)
            for cam in self.cameras:
                self._intrinsics[cam] = self._camera_matrix(m, cam)
        q, qd = np.full(self.num_columns, np.nan), np.full(self.num_columns, np.nan)
        for c, adr in sc.qpos_of_column.items():
            if c < self.num_columns:
                q[c] = d.qpos[adr]
                qd[c] = d.qvel[self._dofs[c]]
        self._q.append(q)
        self._qd.append(qd)
        for cam in self.cameras:
            import mujoco

            cid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam)
            pose = np.eye(4)
            pose[:3, :3] = d.cam_xmat[cid].reshape(3, 3) @ MUJOCO_TO_OPENCV
            pose[:3, 3] = d.cam_xpos[cid]
            self._poses[cam].append(pose)

    @staticmethod
    def _dof_of_column(sc: Any) -> dict[int, int]:
        """qvel address of each simulated column (the dof of the joint whose qpos address the column writes)."""
        by_qpos = {int(a): j for j, a in enumerate(sc.model.jnt_qposadr)}
        return {c: int(sc.model.jnt_dofadr[by_qpos[adr]]) for c, adr in sc.qpos_of_column.items()}

    def _camera_matrix(self, m: Any, cam: str) -> NDArray[np.float64]:
        """Pinhole K [px] of a MuJoCo camera rendered at ``width`` x ``height`` (square pixels, centred principal
        point, ``fovy`` the vertical field of view)."""
        import mujoco

        cid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam)
        if cid < 0:
            raise ValidationError("ReplayRecorder.cameras", "cameras of the replay scene", repr(cam))
        w, h = self.size
        if w <= 0 or h <= 0:
            raise ValidationError("ReplayRecorder.size", "the rendered width and height [px]", f"{w} x {h}")
        f = 0.5 * h / np.tan(np.deg2rad(float(m.cam_fovy[cid])) / 2)
        return np.array([[f, 0.0, w / 2], [0.0, f, h / 2], [0.0, 0.0, 1.0]])

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """The recorded arrays (see the class docstring); empty before the first frame."""
        if not self._q:
            return {}
        out = {"q": np.stack(self._q), "qd": np.stack(self._qd)}
        for cam in self.cameras:
            out[f"camera/{cam}/intrinsics"] = self._intrinsics[cam]
            out[f"camera/{cam}/pose"] = np.stack(self._poses[cam])
        return out


def check_replay_state(state: Any, num_frames: int, num_columns: int, where: str) -> dict[str, NDArray[np.float64]]:
    """Validated copy of an episode's replay state (see :class:`ReplayRecorder`); ValidationError naming the key."""
    if not isinstance(state, dict):
        raise ValidationError(where, "a dict of arrays from ReplayRecorder.arrays()", type(state).__name__)
    out: dict[str, NDArray[np.float64]] = {}
    for key, value in state.items():
        arr = np.asarray(value, dtype=np.float64)
        if key in STATE_KEYS:
            want: tuple[int, ...] = (num_frames, num_columns)
        elif key.startswith("camera/") and key.endswith("/intrinsics"):
            want = (3, 3)
        elif key.startswith("camera/") and key.endswith("/pose"):
            want = (num_frames, 4, 4)
        else:
            raise ValidationError(f"{where}[{key!r}]", f"one of {STATE_KEYS} or camera/<name>/(intrinsics|pose)", key)
        if arr.shape != want:
            raise ValidationError(f"{where}[{key!r}]", f"shape {want}", str(arr.shape))
        out[key] = arr
    if "q" in out and "qd" not in out:
        raise ValidationError(where, "q with qd", "q only")
    return out
