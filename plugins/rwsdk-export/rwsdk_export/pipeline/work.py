"""One unit of work of a batch run: one demo file on one embodiment, with its augmentations.

A unit's output is a directory ``work/<unit_id>/`` written under a temporary name and renamed when complete
(atomic): per kept episode ``<episode_id>.demo.npz`` and ``.traj.npz`` (rwsdk native files), optionally
``<episode_id>.frames.npz``, and ``unit.json`` listing the episodes with their replay reports and the counts.

Arms are retargeted with ``retime=True`` unless the config's ``[retarget] retime = false``
(the embodiments that declare the ``retime`` capability, as ``rwsdk replay``): a retimed trajectory has more frames than its demo,
maps them back through ``metadata["source_time"]`` (saved with the trajectory), and is replayed and rendered
against the demo through it; ``unit.json`` records each episode's ``retime``.

Every kind runs the same stages (hands, humanoids and arm + hand composites replay kinematically in MuJoCo). An
augmenter that declares ``embodiment_kinds`` (a frozenset of ``info()["kind"]`` values its demos are meant for, e.g.
``hand_mirror``: arms, since it swaps the hand's side and drops the body) is skipped for the other kinds; the unit
counts it under ``skipped`` and its reason under ``reasons``. A demo without hands (a BVH body) is retargeted with
the embodiment's default hand.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import traceback
from pathlib import Path
from typing import Any


def recording_name(demo_path: Path, folder: Path) -> str:
    """A filesystem-safe name of one input, unique within the input folder and stable across runs.

    The path relative to ``folder``, its file suffix dropped (a folder recording keeps its whole name), each part
    percent-encoded (``urllib.parse.quote``: only letters, digits and ``_.-~`` stay) and the parts joined by ``+``
    (which the encoding escapes), so ``a/demo.npz`` -> ``a+demo`` and ``b/demo.npz`` -> ``b+demo``; a file at the
    top of the folder keeps its stem (``pp0.npz`` -> ``pp0``). Inputs differing only in their suffix
    (``demo.npz``, ``demo.h5``) get one name: :func:`rwsdk_export.pipeline.runner.plan` refuses them.
    """
    from urllib.parse import quote

    rel = Path(demo_path).relative_to(folder)
    last = rel.name if Path(demo_path).is_dir() else rel.stem
    return "+".join(quote(part, safe="") for part in (*rel.parts[:-1], last))


def unit_id(demo_path: Path, embodiment: str, folder: Path | None = None) -> str:
    """``<recording_name>__<embodiment>``; without ``folder`` the file's stem is the name."""
    name = Path(demo_path).stem if folder is None else recording_name(Path(demo_path), Path(folder))
    return f"{name}__{embodiment}"


class _Stage:
    """Remembers the stage a failure happened in, and the time spent in each stage (:attr:`timing`).

    Setting :attr:`name` closes the previous stage: its wall and CPU seconds (``time.perf_counter``,
    ``time.process_time``: this process alone, so a loaded machine shows in wall, not CPU) are added under its name.
    """

    def __init__(self) -> None:
        import time

        self._name, self._clock = "read", time
        self._t0 = (time.perf_counter(), time.process_time())
        self.timing: dict[str, dict[str, float]] = {}

    @property
    def name(self) -> str:
        return self._name

    @name.setter
    def name(self, value: str) -> None:
        self.close()
        self._name = value

    def close(self) -> None:
        """Add the time since the last stage change to the current stage."""
        now = (self._clock.perf_counter(), self._clock.process_time())
        t = self.timing.setdefault(self._name, {"wall_s": 0.0, "cpu_s": 0.0})
        t["wall_s"] += now[0] - self._t0[0]
        t["cpu_s"] += now[1] - self._t0[1]
        self._t0 = now


def run_unit(cfg: dict[str, Any], demo_path: str, embodiment: str, work_dir: str, source: str | None = None) -> dict[str, Any]:
    """Process one unit; returns the manifest record (``status`` ``done`` or ``failed`` with stage and error).

    Any exception is caught and recorded: a bad demo must not stop the run. ``source``: the input's path as the
    run's driver knows it, when ``demo_path`` is a copy shipped to a Ray worker
    (:mod:`rwsdk_export.pipeline.ray_backend`): the record, ``unit.json``, the demo's provenance and error messages
    name it instead of the copy.
    """
    stage = _Stage()
    path = Path(demo_path)
    uid = unit_id(path, embodiment, cfg.get("folder"))
    shown = source or str(path)
    try:
        counts, episodes, tmp = _process(cfg, path, embodiment, Path(work_dir), uid, stage, shown)
    except Exception as exc:  # recorded with its stage and reason; the run goes on
        msg = str(exc).replace(str(path), shown)
        return {
            "unit": uid,
            "demo": shown,
            "embodiment": embodiment,
            "status": "failed",
            "stage": stage.name,
            "error_type": type(exc).__name__,
            "error": msg.splitlines()[0] if msg else type(exc).__name__,
            "traceback": traceback.format_exc(limit=3).replace(str(path), shown),
        }
    final = Path(work_dir) / uid
    try:
        os.replace(tmp, final)
    except OSError:  # another process (an orphaned worker of a killed run) finished this unit first: keep its result
        if not (final / "unit.json").is_file():
            raise
        shutil.rmtree(tmp, ignore_errors=True)
    return {"unit": uid, "demo": shown, "embodiment": embodiment, "status": "done", "episodes": episodes, "counts": counts}


def _process(
    cfg: dict[str, Any], path: Path, embodiment: str, work: Path, uid: str, stage: _Stage, shown: str
) -> tuple[dict, list, Path]:
    from rwsdk.plugins import has_capability
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import get_embodiment
    from rwsdk_export.pipeline.prepare import applies, augmented, canonical_demo, read_demo

    def named(d: Any) -> Any:  # a shipped copy: the provenance names the driver's input
        if shown == str(path):
            return d
        prov = {k: v.replace(str(path), shown) if isinstance(v, str) else v for k, v in d.provenance.items()}
        return d.replace(provenance=prov)

    stage.name = "read"  # read, canonicalize and augment are cached per demo (rwsdk_export.pipeline.prepare)
    read_demo(cfg, path)
    stage.name = "canonicalize"
    demo = canonical_demo(cfg, path, resolve=False)
    if cfg.get("resolve_penetration", False):
        stage.name = "resolve_penetration"
        demo = canonical_demo(cfg, path)
    demo = named(demo)
    emb = get_embodiment(embodiment)
    sim = get_plugin("simulator", cfg["simulator"])
    candidates = [("orig", demo)]
    counts = {"augmented": 0, "rejected": 0, "skipped": 0, "replay_failed": 0, "kept": 0, "retimed": 0, "reasons": {}}
    kind = emb.info().get("kind")
    retime = {"retime": True} if cfg.get("retime", True) and has_capability(emb, "retime") else {}
    stage.name = "augment"
    for name, options in cfg["augment"]:
        aug = get_plugin("augmenter", name)
        if not applies(aug, kind):  # declared: the kinds its demos are meant for
            kinds = type(aug).embodiment_kinds
            counts["skipped"] += 1
            counts["reasons"][f"{name}: skipped"] = f"applies to {', '.join(sorted(kinds))} embodiments, not {kind!r}"
            continue
        out = augmented(cfg, path, name, options)
        if isinstance(out, str):  # AugmentationRejected's reason
            counts["rejected"] += 1
            counts["reasons"][f"{name}: rejected"] = out
            continue
        candidates += [(f"{name}{i}", named(d)) for i, d in enumerate(out)]
        counts["augmented"] += len(out)
    work.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{uid}.", dir=work))
    try:
        episodes = _episodes(cfg, candidates, emb, sim, retime, uid, tmp, counts, stage)
    except BaseException:  # a failed unit leaves no staging folder behind (it is recorded as failed, not resumed)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    stage.close()
    seconds = {k: {kk: round(vv, 3) for kk, vv in v.items()} for k, v in stage.timing.items()}
    (tmp / "unit.json").write_text(
        json.dumps(
            {"unit": uid, "demo": shown, "embodiment": embodiment, "episodes": episodes, "counts": counts, "timing": seconds},
            indent=2,
            default=str,
        )
    )
    return counts, [e["episode_id"] for e in episodes], tmp


def _episodes(
    cfg: dict[str, Any], candidates: list[tuple[str, Any]], emb: Any, sim: Any, retime: dict[str, Any], uid: str, tmp: Path,
    counts: dict[str, Any], stage: _Stage,
) -> list[dict[str, Any]]:  # fmt: skip
    """Retarget, replay (and render) each candidate; write the kept episodes' files to ``tmp``; their records."""
    from rwsdk_augment import acting_hand

    from rwsdk.io.native import save
    from rwsdk.retargeting import retarget

    episodes = []
    for tag, d in candidates:
        stage.name = "retarget"
        hand = {"hand": acting_hand(d)} if d.hands else {}  # a body-only demo (BVH) has no acting hand
        traj = retarget(d, emb, estimator_options=cfg.get("estimator_options") or None, **hand, **retime)
        stage.name = "replay"
        # frames are rendered only for an episode that is exported: in the same pass for the original when it is kept
        # whatever its replay does, else after a successful replay, by a second replay with the camera (the replay is
        # deterministic: the same report, state and frames as one pass with the camera; a failed augmented episode, the
        # common case on a real take, costs no rendering)
        keep_anyway = bool(cfg["keep_failed"]) and tag == "orig"
        report, frames, recorder, visual = _replay(cfg, sim, emb, traj, d, f"{uid}__{tag}", render=keep_anyway)
        if report["success"] and cfg.get("render") and not frames:
            stage.name = "render"
            report, frames, recorder, visual = _replay(cfg, sim, emb, traj, d, f"{uid}__{tag}", render=True)
        if not report["success"]:
            counts["replay_failed"] += 1
            counts["reasons"][f"{tag}: replay failed"] = report.get("reason", "")
            if not keep_anyway:
                continue
        eid = f"{uid}__{tag}"
        stage.name = "save"
        save(d, tmp / f"{eid}.demo.npz")
        save(traj, tmp / f"{eid}.traj.npz")
        if recorder.arrays():
            import numpy as np

            np.savez_compressed(tmp / f"{eid}.state.npz", **recorder.arrays())
        if frames:
            import numpy as np

            np.savez_compressed(tmp / f"{eid}.frames.npz", **frames)
        timing = traj.metadata.get("retime")
        episodes.append({"episode_id": eid, "augmentation": tag, "success": bool(report["success"]), "report": report,
                         "render_randomization": visual, "retime": timing})  # fmt: skip
        counts["kept"] += 1
        counts["retimed"] += int(bool(timing and timing.get("retimed")))
    return episodes


def _replay(
    cfg: dict[str, Any], sim: Any, emb: Any, traj: Any, demo: Any, eid: str, render: bool
) -> tuple[dict[str, Any], dict[str, Any], Any, dict[str, Any] | None]:
    """Replay one episode; with ``render`` and a ``[render]`` section, grab its cameras on every frame. Returns the
    report (dict), the frames (camera -> (T, H, W, 3) uint8; empty without rendering), the
    :class:`rwsdk_export.replay_state.ReplayRecorder` of the simulated state and the visual randomization used."""
    from rwsdk_export.replay_state import ReplayRecorder

    r = cfg.get("render") or {}
    cams, size = tuple(r.get("cameras", ())), (r.get("width", 0), r.get("height", 0))
    recorder = ReplayRecorder(sim, len(traj.joint_names), cams, *size)  # the simulated state for observation.state
    visual = None
    if not (render and r):
        return sim.replay(emb, traj, demo, mode=cfg["mode"], on_frame=recorder).to_dict(), {}, recorder, None
    from rwsdk_augment import render_randomization

    from rwsdk_export.render import episode_randomization, replay_with_frames

    visual = render_randomization(demo)
    if visual is None and r.get("randomize") is not None:
        visual = episode_randomization(r["randomize"], eid)
    cell = None if visual is not None else r.get("mesh_cell")  # a randomized view renders its own copy
    rep, frames = replay_with_frames(
        sim, emb, traj, demo, cameras=cams, width=r["width"], height=r["height"], mode=cfg["mode"], randomize=visual,
        after_frame=recorder, mesh_cell=cell, quality=r.get("quality", "full"),
    )  # fmt: skip
    return rep.to_dict(), frames, recorder, visual
