"""The human demo in a viser scene: hand keypoints and bones, object meshes, body skeleton.

Every track is drawn once and re-posed per frame by :meth:`DemoLayer.show`; a track that is
invalid at a frame is hidden there (its NaN data are never drawn or replaced).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import FileFormatError

# MediaPipe 21-keypoint hand: five finger chains from the wrist (0), plus the palm's knuckle line.
HAND_BONES: tuple[tuple[int, int], ...] = tuple(
    [(0, 1), (1, 2), (2, 3), (3, 4)]
    + [(a, b) for base in (5, 9, 13, 17) for a, b in ((0, base), (base, base + 1), (base + 1, base + 2), (base + 2, base + 3))]
    + [(5, 9), (9, 13), (13, 17)]
)
HAND_COLORS: dict[str, tuple[int, int, int]] = {"right": (230, 60, 40), "left": (40, 110, 230)}
OBJECT_COLOR: tuple[int, int, int] = (60, 180, 90)
BODY_COLOR: tuple[int, int, int] = (200, 150, 40)


def object_mesh(track: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(V, 3) vertices [m] (``track.scale`` applied) and (F, 3) faces of an ObjectTrack's mesh, or None."""
    import trimesh

    if track.mesh is None:
        return None
    mesh = track.mesh
    if not isinstance(mesh, trimesh.Trimesh):
        try:
            mesh = trimesh.load(str(mesh), force="mesh")
        except Exception as exc:  # trimesh raises ValueError / KeyError / OSError on unreadable files
            raise FileFormatError(str(track.mesh), f"mesh of object {track.name!r} cannot be read: {exc}") from exc
    v = np.asarray(mesh.vertices, float) * float(track.scale)
    return v.astype(np.float32), np.asarray(mesh.faces, np.uint32)


def hand_at(track: Any, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frame ``i`` of a HandTrack: (21, 3) float32 keypoints [m], (21,) bool present, (B, 2) bones with both ends present.

    A keypoint is present where ``keypoint_valid`` (if given) says so and it is finite; missing
    keypoints are left out of the drawing, never moved somewhere.
    """
    kp = np.asarray(track.keypoints[i], np.float32)
    seen = np.isfinite(kp).all(axis=1)
    if track.keypoint_valid is not None:
        seen &= np.asarray(track.keypoint_valid[i], bool)
    bones = np.array(HAND_BONES)
    return kp, seen, bones[seen[bones[:, 0]] & seen[bones[:, 1]]]


class DemoLayer:
    """Draws ``demo`` (an HOIDemo) under the scene node ``/demo`` of viser ``server``."""

    def __init__(self, server: Any, demo: Any, meshes: list[Any] | None = None) -> None:
        """``meshes``: each object's :func:`object_mesh`, when the caller read them already (default: read here)."""
        self.demo = demo
        self._hands: list[tuple[Any, Any, Any]] = []
        self._objects: list[tuple[Any, Any]] = []
        self._body: tuple[Any, Any, Any] | None = None
        scene = server.scene
        for h in demo.hands:
            color = HAND_COLORS.get(h.side, (220, 220, 220))
            kp, seen, bones = hand_at(h, self._first_valid(h.valid))  # the drawing starts from data; show(i) re-poses it
            start_pts = kp[seen] if seen.any() else np.zeros((1, 3), np.float32)
            start_lines = kp[bones] if len(bones) else np.zeros((1, 2, 3), np.float32)
            pts = scene.add_point_cloud(
                f"/demo/hand_{h.side}/keypoints", start_pts, color, point_size=0.012, point_shape="circle", precision="float32"
            )
            lines = scene.add_line_segments(f"/demo/hand_{h.side}/bones", start_lines, color, thickness=0.005)
            self._hands.append((h, pts, lines))
        for n, o in enumerate(demo.objects):
            mesh = object_mesh(o) if meshes is None else meshes[n]
            if mesh is None:
                handle = scene.add_icosphere(f"/demo/objects/{o.name}", radius=0.02, color=OBJECT_COLOR)
            else:
                handle = scene.add_mesh_simple(f"/demo/objects/{o.name}", mesh[0], mesh[1], color=OBJECT_COLOR)
            self._objects.append((o, handle))
        if demo.body is not None:
            b = demo.body
            parents = b.parents or ()
            edges = np.array([(j, p) for j, p in enumerate(parents) if p >= 0], int).reshape(-1, 2)
            pos = np.nan_to_num(b.positions[self._first_valid(b.valid)]).astype(np.float32)
            pts = scene.add_point_cloud(
                "/demo/body/joints", pos, BODY_COLOR, point_size=0.03, point_shape="circle", precision="float32"
            )
            lines = scene.add_line_segments("/demo/body/bones", pos[edges], BODY_COLOR, thickness=0.012) if len(edges) else None
            self._body = (pts, lines, edges)

    @staticmethod
    def _first_valid(valid: np.ndarray | None) -> int:
        if valid is None or not np.any(valid):
            return 0
        return int(np.argmax(valid))

    def show(self, i: int) -> None:
        """Pose every track at demo frame ``i`` (0 <= i < demo.num_frames)."""
        for h, pts, lines in self._hands:
            ok = h.valid is None or bool(h.valid[i])
            kp, seen, bones = hand_at(h, i) if ok else (None, None, None)
            pts.visible = ok and len(kp) > 0
            lines.visible = ok and len(bones) > 0
            if pts.visible:
                pts.points = kp[seen]
            if lines.visible:
                lines.points = kp[bones]
        for o, handle in self._objects:
            ok = o.valid is None or bool(o.valid[i])
            handle.visible = ok
            if ok:
                handle.position, handle.wxyz = o.poses[i][:3, 3], matrix_to_quat_wxyz(o.poses[i][:3, :3])
        if self._body is not None:
            b, (pts, lines, edges) = self.demo.body, self._body
            ok = b.valid is None or bool(b.valid[i])
            pts.visible = ok
            if lines is not None:
                lines.visible = ok
            if ok:
                pos = b.positions[i].astype(np.float32)
                pts.points = pos
                if lines is not None:
                    lines.points = pos[edges]
