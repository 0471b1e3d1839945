"""The native file format: one ``.npz`` per object, arrays plus a JSON header.

Why npz: it is numpy's own lossless container (float64 arrays round-trip bit for bit), needs no
extra dependency, and is readable from any language with a zip and npy reader. The header is a
JSON document stored as the ``__rwsdk__`` entry with the schema name, ``schema_version``,
units and quaternion order, so a file says what it holds. Files are written atomically.

A file from a newer schema version than :data:`SCHEMA_VERSION` fails with
:class:`SchemaVersionError` instead of being half-read. Version 2 added a trajectory's objects
(``RobotTrajectory.objects``); a version 1 trajectory file loads with none.

A trajectory's object meshes stay inside the file's trust boundary: a mesh file inside the folder the trajectory
is written to is stored as a path relative to that folder (and on reading must resolve, symlinks followed, inside
the reading file's folder); any other mesh is embedded (vertices and faces).
"""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path
from typing import Any, cast

import numpy as np

from rwsdk.conventions import QUATERNION_ORDER
from rwsdk.core.body import BodyTrack
from rwsdk.core.demo import Camera, HOIDemo, Segment
from rwsdk.core.hand import HandTrack
from rwsdk.core.object import ObjectTrack
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.errors import FileFormatError, RwsdkError, SchemaVersionError, ValidationError
from rwsdk.io.atomic import atomic_write
from rwsdk.io.input_files import MAX_ARRAY_BYTES, check_array_file, loads_json

SCHEMA_VERSION = 2  # 2: RobotTrajectory.objects
HEADER_KEY = "__rwsdk__"
DEMO_SCHEMA = "rwsdk.hoidemo"
TRAJECTORY_SCHEMA = "rwsdk.robot_trajectory"
UNITS = {"length": "m", "angle": "rad", "time": "s"}

_HAND_ARRAYS = ("timestamps", "keypoints", "valid", "confidence", "keypoint_valid", "wrist_pose", "mano_pose", "mano_betas")
_OBJECT_ARRAYS = ("timestamps", "poses", "valid")
_BODY_ARRAYS = ("timestamps", "positions", "root_pose", "valid")
_TRAJ_ARRAYS = (
    "timestamps",
    "q",
    "qd",
    "ee_poses",
    "gripper",
    "pos_residual",
    "rot_residual",
    "converged",
    "limit_violation",
    "self_collision",
    "targets",
)


def _json(value: Any, what: str) -> Any:
    try:
        return json.loads(json.dumps(value))
    except (TypeError, ValueError) as exc:
        raise ValidationError(what, "JSON-serialisable values", str(exc)) from None


def _put(arrays: dict[str, np.ndarray], prefix: str, obj: Any, names: tuple[str, ...]) -> None:
    for n in names:
        v = getattr(obj, n)
        if v is not None:
            arrays[f"{prefix}{n}"] = np.asarray(v)


def _write(path: str | Path, header: dict, arrays: dict[str, np.ndarray]) -> Path:
    path = Path(path)
    header = {"schema_version": SCHEMA_VERSION, "units": UNITS, "quaternion_order": QUATERNION_ORDER, **header}
    arrays[HEADER_KEY] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    with atomic_write(path) as fh:
        # numpy's stub lets **kwds bind allow_pickle: bool; the keys here are array names only.
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path


def save_demo(demo: HOIDemo, path: str | Path) -> Path:
    """Write ``demo`` losslessly to ``path`` (``.npz``), atomically. Returns the path."""
    arrays: dict[str, np.ndarray] = {"timestamps": demo.timestamps}
    hands, objects = [], []
    for i, h in enumerate(demo.hands):
        _put(arrays, f"hand{i}/", h, _HAND_ARRAYS)
        hands.append({"side": h.side})
    for i, o in enumerate(demo.objects):
        _put(arrays, f"object{i}/", o, _OBJECT_ARRAYS)
        mesh: Any = None
        if isinstance(o.mesh, str):
            mesh = {"path": o.mesh}
        elif o.mesh is not None:
            tm = cast(Any, o.mesh)  # not a str, and __post_init__ turns a Path into str: a trimesh object (untyped)
            arrays[f"object{i}/mesh_vertices"] = np.asarray(tm.vertices, dtype=float)
            arrays[f"object{i}/mesh_faces"] = np.asarray(tm.faces, dtype=np.int64)
            mesh = {"embedded": True}
        objects.append({"name": o.name, "scale": o.scale, "tags": list(o.tags), "uid": o.uid, "mesh": mesh})
    body = None
    if demo.body is not None:
        _put(arrays, "body/", demo.body, _BODY_ARRAYS)
        body = {"joint_names": list(demo.body.joint_names), "parents": demo.body.parents, "skeleton": demo.body.skeleton}
    camera = None
    if demo.camera is not None:
        camera = {"width": demo.camera.width, "height": demo.camera.height}
        _put(arrays, "camera/", demo.camera, ("intrinsics", "T_world_camera"))
    if demo.T_canonical_world is not None:
        arrays["T_canonical_world"] = demo.T_canonical_world
    header = {
        "schema": DEMO_SCHEMA,
        "frame": demo.frame,
        "task": demo.task,
        "hands": hands,
        "objects": objects,
        "body": body,
        "camera": camera,
        "segments": [vars(s) for s in demo.segments],
        "provenance": _json(demo.provenance, "HOIDemo.provenance"),
    }
    return _write(path, header, arrays)


def save_trajectory(traj: RobotTrajectory, path: str | Path) -> Path:
    """Write ``traj`` losslessly to ``path`` (``.npz``), atomically, its objects too. Returns the path.

    Raises:
        ValidationError: metadata that is not JSON, or an object mesh file that cannot be read to embed it.
    """
    arrays: dict[str, np.ndarray] = {}
    _put(arrays, "", traj, _TRAJ_ARRAYS)
    folder = Path(path).resolve().parent
    objects = [_put_trajectory_object(arrays, i, o, folder) for i, o in enumerate(traj.objects)]
    header = {
        "schema": TRAJECTORY_SCHEMA,
        "embodiment": traj.embodiment,
        "joint_names": list(traj.joint_names),
        "metadata": _json(traj.metadata, "RobotTrajectory.metadata"),
        "objects": objects,
    }
    return _write(path, header, arrays)


def _put_trajectory_object(arrays: dict[str, np.ndarray], i: int, o: ObjectTrack, folder: Path) -> dict[str, Any]:
    """Arrays ``object<i>/poses`` and ``/valid`` (the trajectory's clock); the mesh as a path relative to ``folder``
    when the file is inside it, else embedded (``object<i>/mesh_vertices``, ``/mesh_faces``)."""
    arrays[f"object{i}/poses"], arrays[f"object{i}/valid"] = o.poses, o.valid
    mesh: Any = None
    if isinstance(o.mesh, str) and Path(o.mesh).resolve().is_relative_to(folder) and Path(o.mesh).is_file():
        mesh = {"path": Path(o.mesh).resolve().relative_to(folder).as_posix()}
    elif o.mesh is not None:
        tm: Any = o.mesh  # a trimesh object (untyped), or a file outside the folder: embedded unscaled (scale kept)
        if isinstance(o.mesh, str):
            import trimesh

            try:
                tm = trimesh.load(o.mesh, force="mesh")
            except Exception as exc:  # trimesh raises many kinds for a missing or bad file
                raise ValidationError(
                    f"RobotTrajectory.objects[{o.name}].mesh", "a readable mesh file to embed", f"{o.mesh} ({exc})"
                ) from None
        arrays[f"object{i}/mesh_vertices"] = np.asarray(tm.vertices, dtype=float)
        arrays[f"object{i}/mesh_faces"] = np.asarray(tm.faces, dtype=np.int64)
        mesh = {"embedded": True, "source": Path(o.mesh).name if isinstance(o.mesh, str) else None}
    return {"name": o.name, "scale": o.scale, "tags": list(o.tags), "uid": o.uid, "mesh": mesh}


def save(obj: HOIDemo | RobotTrajectory, path: str | Path) -> Path:
    """Write a demo or a trajectory in the native format."""
    if isinstance(obj, HOIDemo):
        return save_demo(obj, path)
    if isinstance(obj, RobotTrajectory):
        return save_trajectory(obj, path)
    raise ValidationError("save(obj)", "an HOIDemo or RobotTrajectory", type(obj).__name__)


def read_header(path: str | Path) -> tuple[dict, Any]:
    """Open a native file; returns (header, npz). Raises FileFormatError / SchemaVersionError."""
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(path, "no such file")
    check_array_file(path, MAX_ARRAY_BYTES)  # regular file, every member's claimed size within the limit
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise FileFormatError(path, f"not a readable npz file ({exc})") from None
    if not hasattr(npz, "files") or HEADER_KEY not in npz.files:
        raise FileFormatError(path, f"not an rwsdk native file (no {HEADER_KEY} header)")
    try:
        header = loads_json(npz[HEADER_KEY].tobytes().decode(), path, "header JSON")
    except RwsdkError:
        raise
    except (ValueError, UnicodeDecodeError, zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
        raise FileFormatError(path, f"corrupt header ({exc})") from None
    if not isinstance(header, dict):
        raise FileFormatError(path, f"header is a JSON {type(header).__name__}, not an object")
    version = header.get("schema_version")
    if not isinstance(version, int):
        raise FileFormatError(path, f"header has no integer schema_version (got {version!r})")
    if version > SCHEMA_VERSION:
        raise SchemaVersionError(path, version, SCHEMA_VERSION)
    return header, npz


def _get(npz: Any, key: str, path: Path) -> np.ndarray | None:
    if key not in npz.files:
        return None
    try:
        return npz[key]
    except (ValueError, zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
        raise FileFormatError(path, f"array {key!r} is corrupt ({exc})") from None


def _check_mesh(verts: np.ndarray, faces: np.ndarray, path: Path, what: str) -> None:
    """An embedded mesh: (V, 3) finite float vertices, (F, 3) integer faces indexing them (checked before trimesh,
    which loops over a (1e12, 0) faces array for hours)."""
    if verts.ndim != 2 or verts.shape[1] != 3 or verts.dtype.kind not in "fiu" or not np.isfinite(verts).all():
        raise FileFormatError(path, f"{what}/mesh_vertices: expected finite (V, 3) numbers, got {verts.dtype} {verts.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.dtype.kind not in "iu":
        raise FileFormatError(path, f"{what}/mesh_faces: expected (F, 3) integers, got {faces.dtype} {faces.shape}")
    if faces.size and (faces.min() < 0 or faces.max() >= len(verts)):
        raise FileFormatError(path, f"{what}/mesh_faces: an index outside the {len(verts)} vertices")


def _need(npz: Any, key: str, path: Path) -> np.ndarray:
    arr = _get(npz, key, path)
    if arr is None:
        raise FileFormatError(path, f"missing array {key!r}")
    return arr


def load(path: str | Path) -> HOIDemo | RobotTrajectory:
    """Read a native file written by :func:`save` (demo or trajectory)."""
    path = Path(path)
    header, npz = read_header(path)
    try:
        with npz:
            if header.get("schema") == DEMO_SCHEMA:
                return _load_demo(header, npz, path)
            if header.get("schema") == TRAJECTORY_SCHEMA:
                return _load_trajectory(header, npz, path)
    except RwsdkError:
        raise
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as exc:
        raise FileFormatError(path, f"malformed header ({type(exc).__name__}: {exc})") from None
    raise FileFormatError(path, f"unknown schema {header.get('schema')!r}")


def load_demo(path: str | Path) -> HOIDemo:
    """Read a native demo file; a trajectory file is a FileFormatError."""
    obj = load(path)
    if not isinstance(obj, HOIDemo):
        raise FileFormatError(path, "holds a robot trajectory, not a demo")
    return obj


def load_trajectory(path: str | Path) -> RobotTrajectory:
    """Read a native trajectory file; a demo file is a FileFormatError."""
    obj = load(path)
    if not isinstance(obj, RobotTrajectory):
        raise FileFormatError(path, "holds a demo, not a robot trajectory")
    return obj


def _load_demo(header: dict, npz: Any, path: Path) -> HOIDemo:
    hands = []
    for i, h in enumerate(header["hands"]):
        kw: dict[str, Any] = {n: _get(npz, f"hand{i}/{n}", path) for n in _HAND_ARRAYS}
        hands.append(HandTrack(side=h["side"], **kw))
    objects = []
    for i, o in enumerate(header["objects"]):
        kw = {n: _get(npz, f"object{i}/{n}", path) for n in _OBJECT_ARRAYS}
        mesh = o.get("mesh")
        if mesh and mesh.get("embedded"):
            mesh = _embedded_mesh(npz, i, path)
        elif mesh:
            mesh = mesh["path"]
        objects.append(ObjectTrack(name=o["name"], mesh=mesh, scale=o["scale"], tags=tuple(o["tags"]), uid=o["uid"], **kw))
    body = None
    if header.get("body"):
        b = header["body"]
        kw = {n: _get(npz, f"body/{n}", path) for n in _BODY_ARRAYS}
        body = BodyTrack(joint_names=tuple(b["joint_names"]), parents=b["parents"], skeleton=b["skeleton"], **kw)
    camera = None
    if header.get("camera") is not None:
        c = header["camera"]
        camera = Camera(_get(npz, "camera/intrinsics", path), _get(npz, "camera/T_world_camera", path), c["width"], c["height"])
    return HOIDemo(
        timestamps=_need(npz, "timestamps", path),
        hands=tuple(hands),
        objects=tuple(objects),
        body=body,
        camera=camera,
        segments=tuple(Segment(**s) for s in header["segments"]),
        task=header["task"],
        frame=header["frame"],
        T_canonical_world=_get(npz, "T_canonical_world", path),
        provenance=header["provenance"],
    )


def _load_trajectory(header: dict, npz: Any, path: Path) -> RobotTrajectory:
    kw: dict[str, Any] = {n: _get(npz, n, path) for n in _TRAJ_ARRAYS}
    if kw["q"] is None or kw["timestamps"] is None:
        raise FileFormatError(path, "trajectory file lacks 'q' or 'timestamps'")
    objects = tuple(_load_trajectory_object(npz, i, o, kw["timestamps"], path) for i, o in enumerate(header.get("objects", [])))
    return RobotTrajectory(
        embodiment=header["embodiment"], joint_names=tuple(header["joint_names"]), metadata=header["metadata"],
        objects=objects, **kw,
    )  # fmt: skip


def _embedded_mesh(npz: Any, i: int, path: Path) -> Any:
    """The trimesh of object ``i``'s mesh stored in the file (``object<i>/mesh_vertices`` / ``mesh_faces``), checked."""
    import trimesh

    verts, faces = _need(npz, f"object{i}/mesh_vertices", path), _need(npz, f"object{i}/mesh_faces", path)
    _check_mesh(verts, faces, path, f"object{i}")
    return trimesh.Trimesh(verts, faces, process=False)


def _load_trajectory_object(npz: Any, i: int, o: dict, timestamps: np.ndarray, path: Path) -> ObjectTrack:
    """Object ``i`` of a trajectory file; a mesh path must resolve inside the file's folder (the trust boundary)."""
    mesh = o.get("mesh")
    if mesh and mesh.get("embedded"):
        mesh = _embedded_mesh(npz, i, path)
    elif mesh:
        mesh = _confined_mesh_path(path, f"objects[{i}].mesh.path", mesh["path"])
    return ObjectTrack(
        name=o["name"], timestamps=timestamps, poses=_need(npz, f"object{i}/poses", path),
        valid=_need(npz, f"object{i}/valid", path), mesh=mesh, scale=o["scale"], tags=tuple(o["tags"]), uid=o["uid"],
    )  # fmt: skip


def _confined_mesh_path(path: Path, key: str, rel: Any) -> str:
    """``rel`` resolved against the file's folder; refused unless it is a relative path staying inside it (symlinks
    resolved) to an existing regular file."""
    folder = path.resolve().parent
    if not isinstance(rel, str) or not rel or Path(rel).is_absolute():
        raise FileFormatError(path, f"{key}: {rel!r} must be a non-empty path relative to the file's folder")
    target = (folder / rel).resolve()
    if not target.is_relative_to(folder):
        raise FileFormatError(path, f"{key}: {rel!r} resolves to {target}, outside the file's folder {folder} (refused)")
    if not target.is_file():
        raise FileFormatError(path, f"{key}: {rel!r}: no such regular file in {folder}")
    return str(target)
