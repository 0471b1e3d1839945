"""Retargeting a demo to one or many embodiments, with reports written as they finish."""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.actions import DEFAULT_GRASP_ESTIMATOR, CanonicalActions, canonical_actions, penetration_stage
from rwsdk.canonical import canonicalize
from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory, with_objects
from rwsdk.errors import KinematicsError, RwsdkError, ValidationError
from rwsdk.io.atomic import atomic_write
from rwsdk.io.native import save
from rwsdk.metrics import trajectory_report
from rwsdk.plugins.capabilities import has_capability
from rwsdk.plugins.registry import Registry, default_registry

GROUP_ALIASES = {"all-arms": "arm", "all-hands": "hand", "all-humanoids": "humanoid"}


def get_embodiment(name: str, registry: Registry | None = None) -> Any:
    """The embodiment plugin ``name`` (PluginNotFoundError lists the installed ones)."""
    return (registry or default_registry()).get("embodiment", name)


def embodiments_of_kind(kind: str, registry: Registry | None = None) -> list[str]:
    """Installed, loadable embodiments whose ``info()["kind"]`` is ``kind`` (arm, hand, humanoid)."""
    reg = registry or default_registry()
    out = []
    for rec in reg.records("embodiment"):
        if rec.status == "loaded" and reg.get("embodiment", rec.name).info().get("kind") == kind:
            out.append(rec.name)
    return out


def expand_embodiments(names: Iterable[str], registry: Registry | None = None) -> list[str]:
    """Resolve aliases such as ``all-arms``; keeps order, drops repeats."""
    out: list[str] = []
    for n in names:
        for m in embodiments_of_kind(GROUP_ALIASES[n], registry) if n in GROUP_ALIASES else [n]:
            if m not in out:
                out.append(m)
    if not out:
        raise ValidationError("--embodiment", "at least one installed embodiment", f"{list(names)} (none installed of that kind)")
    return out


def to_canonical(demo: HOIDemo) -> HOIDemo:
    """The demo in the canonical frame (canonicalized here when it is not yet)."""
    return demo if demo.frame == "canonical" else canonicalize(demo)[0]


def actions_for(
    demo: HOIDemo | CanonicalActions,
    emb: Any,
    hand: str = "right",
    grasp_estimator: str = DEFAULT_GRASP_ESTIMATOR,
    estimator_options: dict[str, Any] | None = None,
    resolve_penetration: bool | dict[str, Any] = False,
) -> CanonicalActions:
    """The canonical actions ``emb`` consumes (its declared ``consumes``) from ``demo``; actions pass through.

    Gripper actions are made for ``hand`` when the embodiment consumes ``"gripper_actions"`` (arms), with its
    ``grasp_options`` (spec ``[grasp]`` defaults) under ``estimator_options``. ``resolve_penetration``: see
    :func:`rwsdk.canonical_actions`.
    """
    if isinstance(demo, CanonicalActions):
        return demo
    consumes = getattr(type(emb), "consumes", frozenset())  # a declared class attribute (rwsdk.actions.CONSUMES)
    if "gripper_actions" not in consumes:
        return canonical_actions(demo, hands=(), resolve_penetration=resolve_penetration)
    options = emb.grasp_options(grasp_estimator, estimator_options)
    return canonical_actions(
        demo, hands=(hand,), grasp_estimator=grasp_estimator, estimator_options=options, resolve_penetration=resolve_penetration
    )


def retarget(
    demo: HOIDemo | CanonicalActions,
    embodiment: str | Any,
    *,
    grasp_estimator: str = DEFAULT_GRASP_ESTIMATOR,
    estimator_options: dict[str, Any] | None = None,
    resolve_penetration: bool | dict[str, Any] = False,
    **options: Any,
) -> RobotTrajectory:
    """Retarget ``demo`` to one embodiment (name or plugin): canonical actions (:func:`rwsdk.canonical_actions`:
    canonicalize, then the grasp estimator where the embodiment consumes gripper actions), then the embodiment's
    ``retarget(actions, **options)``.

    ``options`` (``hand``, ``ik_backend``, ``retime``, ``objective``, ...) go to the embodiment; ``estimator_options`` to
    the grasp estimator. ``resolve_penetration``: run the ``penetration_resolver`` stage first (True or its options;
    :func:`rwsdk.actions.penetration_stage`). The stage's provenance is kept in ``metadata["canonical_actions"]``.
    """
    emb = get_embodiment(embodiment) if isinstance(embodiment, str) else embodiment
    actions = actions_for(demo, emb, options.get("hand", "right"), grasp_estimator, estimator_options, resolve_penetration)
    start = time.perf_counter()
    traj = emb.retarget(actions, **options)
    seconds = time.perf_counter() - start
    meta = dict(traj.metadata)
    meta["ms_per_frame"] = 1e3 * seconds / max(traj.num_frames, 1)  # every kind alike: the whole call (docs/cli.md)
    meta["canonical_actions"] = dict(actions.provenance)
    return _with_demo_objects(_with_metadata(traj, meta), actions.demo)


def _with_demo_objects(traj: RobotTrajectory, demo: HOIDemo) -> RobotTrajectory:
    """``traj`` carrying ``demo``'s objects on its frames when the embodiment placed none itself (arms, hands:
    their trajectories are in the canonical frame, the objects' frame; humanoids place theirs,
    :func:`rwsdk.embodiments.humanoid.objects.object_tracks_for`). A hand retargeted with ``wrist="fixed"``
    is in the human wrist frame, where the canonical poses do not belong: it gets none."""
    if traj.objects or not demo.objects or traj.metadata.get("wrist") == "fixed":
        return traj
    return with_objects(traj, demo.objects)


def _actions_key(
    emb: Any, hand: str, grasp_estimator: str = DEFAULT_GRASP_ESTIMATOR, estimator_options: dict[str, Any] | None = None
) -> str:
    """What :func:`actions_for` makes ``emb``'s actions from: the same key, the same actions (no gripper actions, or one
    estimator with one set of options for one hand)."""
    if "gripper_actions" not in getattr(type(emb), "consumes", frozenset()):
        return "no gripper actions"
    options = emb.grasp_options(grasp_estimator, estimator_options)
    return json.dumps([grasp_estimator, hand, options], sort_keys=True, default=repr)


def _with_metadata(traj: RobotTrajectory, meta: dict) -> RobotTrajectory:
    import dataclasses

    return dataclasses.replace(traj, metadata=meta)


def report_for(emb: Any, traj: RobotTrajectory) -> dict[str, Any]:
    """``trajectory_report`` with the embodiment's limits when it exposes ``joint_limits()``."""
    lims = emb.joint_limits() if has_capability(emb, "joint_limits") else None
    return trajectory_report(traj, *(lims or (None, None)))


@dataclass
class RetargetOutcome:
    """What ``retarget_many`` did for one embodiment: a report, or the error that stopped it."""

    name: str
    report: dict[str, Any]
    trajectory: RobotTrajectory | None = None
    error: str | None = None


def write_json(path: Path, doc: Any) -> None:
    with atomic_write(path, "w") as fh:
        json.dump(doc, fh, indent=2, default=str)
        fh.write("\n")


MAX_COORDINATE_M = 1e3
"""Largest |coordinate| [m] of a demo's keypoints / poses that is retargeted (1e300 overflowed into NaN targets)."""


def check_scale(demo: HOIDemo) -> None:
    """Refuse a demo whose hand keypoints, wrist / object positions or body joints lie beyond :data:`MAX_COORDINATE_M`.

    Raises:
        ValidationError: naming the track and the value.
    """
    arrays = [(f"hand {h.side} keypoints", h.keypoints) for h in demo.hands]
    arrays += [(f"hand {h.side} wrist_pose", h.wrist_pose[..., :3, 3]) for h in demo.hands if h.wrist_pose is not None]
    arrays += [(f"object {o.name} poses", o.poses[..., :3, 3]) for o in demo.objects]
    body = getattr(demo, "body", None)
    arrays += [("body positions", body.positions)] if body is not None else []
    for what, arr in arrays:
        a = np.abs(np.asarray(arr, dtype=float))
        big = np.nanmax(a) if a.size and not np.isnan(a).all() else 0.0
        if big > MAX_COORDINATE_M:
            raise ValidationError(what, f"coordinates within {MAX_COORDINATE_M:g} m", f"{float(big):g} m")


def _useless(traj: RobotTrajectory) -> str | None:
    """Why ``traj`` holds no usable result, else None: no frame converged, non-finite joints, or targets / poses
    that are non-finite on every frame or on a frame called converged. Targets may be NaN on the frames a demo
    marks invalid (a video's frames without a detected hand), which are then not converged."""
    if not np.isfinite(np.asarray(traj.q, dtype=float)).all():
        return "the trajectory's q hold NaN or inf (demo coordinates that overflow or coincide?)"
    n = len(traj.q)
    conv = np.ones(n, bool) if traj.converged is None else np.asarray(traj.converged, bool)
    for field_name in ("targets", "ee_poses"):
        arr = getattr(traj, field_name, None)
        if arr is None or len(arr) != n:
            continue
        finite = np.isfinite(np.asarray(arr, dtype=float).reshape(n, -1)).all(axis=1)
        if n and (not finite.any() or (conv & ~finite).any()):
            return f"the trajectory's {field_name} hold NaN or inf (demo coordinates that overflow or coincide?)"
    conv = traj.converged
    if conv is not None and len(conv) and not np.asarray(conv).any():
        return f"IK converged on 0 of {len(conv)} frames"
    return None


def retarget_many(demo: HOIDemo, names: Sequence[str], out: Path | None = None, **options: Any) -> list[RetargetOutcome]:
    """Retarget to each embodiment in turn; each result is written to ``out/<name>/`` when done.

    One embodiment failing (a typed rwsdk error) is recorded in its report and the others go on.
    ``resolve_penetration`` (an option) runs the penetration stage once, for every embodiment; the canonical actions
    are made once per estimator input (embodiments whose spec defaults give the same grasp options share them);
    ``retime`` goes to the embodiments that declare the ``retime`` capability.
    """
    check_scale(demo)
    canon = to_canonical(demo)
    resolve = options.pop("resolve_penetration", False)
    if resolve:
        canon = penetration_stage(canon, resolve if isinstance(resolve, dict) else None)
    stage = {k: options.pop(k) for k in ("grasp_estimator", "estimator_options") if k in options}
    retime = options.pop("retime", False)  # for the embodiments that declare the capability (arms), not the others
    made: dict[str, CanonicalActions] = {}  # the actions of one estimator input, made once for every embodiment
    outcomes = []
    for name in names:
        try:
            emb = get_embodiment(name)
            key = _actions_key(emb, options.get("hand", "right"), **stage)
            if key not in made:
                made[key] = actions_for(canon, emb, options.get("hand", "right"), **stage)
            extra = {"retime": retime} if retime and has_capability(emb, "retime") else {}
            traj = retarget(made[key], emb, **options, **extra)
            useless = _useless(traj)
            if useless:  # nothing a robot could play: recorded as the embodiment's error, never written as a result
                raise KinematicsError(useless)
            outcome = RetargetOutcome(name, report_for(emb, traj), traj)
        except RwsdkError as exc:
            outcome = RetargetOutcome(name, {"embodiment": name, "error": f"{type(exc).__name__}: {exc}"}, None, str(exc))
        if out is not None:
            sub = Path(out) / name
            if outcome.trajectory is not None:
                save(outcome.trajectory, sub / "trajectory.npz")
                outcome.report["trajectory"] = str(sub / "trajectory.npz")
            write_json(sub / "report.json", outcome.report)
        outcomes.append(outcome)
    return outcomes
