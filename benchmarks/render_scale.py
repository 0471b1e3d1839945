"""Dataset-camera rendering cost per core, where it goes, and the HORA-scale extrapolation (issue 24 item 6).

    .venv/bin/python benchmarks/render_scale.py                                  # 5 arms, TACO take, 128 x 128
    .venv/bin/python benchmarks/render_scale.py --arms panda iiwa7 --episodes 2 --json-out render_scale.json
    MUJOCO_GL=egl .venv/bin/python benchmarks/render_scale.py --gl egl           # on a GPU machine: its EGL driver

For each arm the bundled TACO take (``rwsdk.demo.sample_path()``, 135 frames at 30 fps) is retarget once and
replayed once (``mode="auto"``, as ``rwsdk run``); a copy of the scene's MjData is kept per frame. Each variant then
draws ``--episodes`` episodes of every kept frame with both dataset cameras (``third_person`` and ``wrist``,
``--size`` square, default 128 px) from those states, so only the rendering is timed:

* ``fresh``: a new ``offscreen_renderer`` (GL context) per episode, as ``rwsdk_export.render.replay_with_frames``;
* ``grabber``: one :class:`rwsdk_mujoco.frame_grabber.FrameGrabber` kept across episodes (``full`` / ``fast``);
* ``coarse-fresh``: the scene's visual meshes vertex-clustered on a ``--cells`` grid (``rwsdk_export.render.CoarseView``,
  where importable), a new view (its clustered meshes cached after the first) and renderer per episode; ``coarse``:
  the view built once and drawn by a grabber kept across episodes;
* ``rand``: visual randomization, a new draw per episode: ``fresh`` = a new ``RandomizedView`` + renderer per
  episode, ``grabber`` = the grabber's compiled template with the draw written into it.

CPU time is ``time.process_time`` (every thread of the process: Mesa's llvmpipe rasterizes on its own threads) and,
for the encoder, ``resource.getrusage(RUSAGE_CHILDREN)`` (ffmpeg runs as a child). Per frame it is split into
``mjv_updateScene`` (``Renderer.update_scene``) and ``mjr_render`` + ``glReadPixels`` (``Renderer.render``); per
episode the setup (view copy, compile, GL context) is separate. ``diff`` is the mean absolute pixel difference
[0, 255] of the variant's first episode to the ``fresh`` / ``full`` pictures. The encoder encodes one episode-long
stream per camera (L frames: the drawn ones, each held in turn) with the LeRobot exporter's own ffmpeg commands (AV1
and H.264, ``rwsdk_export.lerobot_video``).

HORA scale: N = 150 000 demos x 5 arms = 750 000 episodes of L frames (L = the take's 135 unless ``--hora-frames``),

    render core-hours = N x (setup_s + L x cameras x cpu_per_image_s + encode_s) / 3600

averaged over the arms (each arm is one fifth of the episodes). The retarget + replay + export of the episodes
without cameras is measured by ``benchmarks/pipeline.py`` (docs/data_engine.md, "HORA-scale cost").
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import _cpu  # the CPU model line, as benchmarks/pipeline.py reports it

ARMS = ("panda", "ur5e", "iiwa7", "kinova_gen3", "xarm7")
CAMERAS = ("third_person", "wrist")
HORA_EPISODES = 150_000 * 5
TARGET_CORE_HOURS = 300.0


def _gl_strings() -> str:
    """GL_RENDERER / GL_VERSION of a tiny offscreen context (llvmpipe = software)."""
    import mujoco

    r = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8)
    try:
        from OpenGL import GL

        return f"{GL.glGetString(GL.GL_RENDERER).decode()} / {GL.glGetString(GL.GL_VERSION).decode()}"
    except Exception as exc:  # PyOpenGL absent or another platform: the benchmark runs all the same
        return f"unknown ({type(exc).__name__})"
    finally:
        r.close()


def _sampled(states: list[Any], n: int | None) -> list[Any]:
    """``n`` states evenly spread over the replay (all of them for None)."""
    if n is None or n >= len(states):
        return states
    return [states[round(i * (len(states) - 1) / max(n - 1, 1))] for i in range(n)]


def _faces(model: Any) -> int:
    """Triangles drawn per image of ``model``'s visible mesh geoms (groups 0-2; a mesh used twice counts twice)."""
    import mujoco

    mesh = mujoco.mjtGeom.mjGEOM_MESH
    return int(
        sum(
            model.mesh_facenum[model.geom_dataid[g]]
            for g in range(model.ngeom)
            if model.geom_type[g] == mesh and model.geom_group[g] < 3
        )
    )


def _replayed(arm: str, demo: Any) -> dict[str, Any]:
    import rwsdk
    from rwsdk.plugins.registry import get_plugin

    emb = rwsdk.get_embodiment(arm)
    t0 = time.perf_counter()
    traj = rwsdk.retarget(demo, emb)
    t1 = time.perf_counter()
    sim = get_plugin("simulator", "mujoco")
    states: list[Any] = []
    c0 = time.process_time()
    report = sim.replay(emb, traj, demo, mode="auto", on_frame=lambda k: states.append(copy.copy(sim.last_scene.data)))
    replay_cpu = time.process_time() - c0
    return {"scene": sim.last_scene, "states": states, "trajectory": traj, "demo": demo, "report": report,
            "retarget_s": t1 - t0, "replay_cpu_s": replay_cpu}  # fmt: skip


class _Clock:
    """Sums CPU seconds of the frame loop's two calls."""

    def __init__(self) -> None:
        self.update = self.render = 0.0

    def frame(self, r: Any, view: Any, state: Any, cams: tuple[str, ...], opt: Any) -> list[Any]:
        """Both images of one frame; a view (render-only copy) is posed like ``state`` first (in the update time)."""
        out = []
        c0 = time.process_time()
        if view is not None:
            view.sync(state)
        self.update += time.process_time() - c0
        data = state if view is None else view.data
        for cam in cams:
            c0 = time.process_time()
            r.update_scene(data, camera=cam, scene_option=opt)
            c1 = time.process_time()
            out.append(r.render())
            self.render += time.process_time() - c1
            self.update += c1 - c0
        return out


def _run_variant(name: str, rp: dict[str, Any], args: argparse.Namespace, opt: Any) -> tuple[dict[str, Any], Any]:
    """Draw ``args.episodes`` episodes with variant ``name``; (timings, first episode's images (n, H, W, 3))."""
    import numpy as np
    from rwsdk_mujoco import RandomizedView, offscreen_renderer
    from rwsdk_mujoco.frame_grabber import FrameGrabber, make_renderer

    scene, states, size = rp["scene"], _sampled(rp["states"], args.frames), args.size
    kind, _, rest = name.partition(":")
    clock, setups, first, grabber, coarse = _Clock(), [], None, None, None
    w0 = time.perf_counter()
    for e in range(args.episodes):
        images: list[Any] = []
        c0 = time.process_time()
        view: Any = None
        if kind == "fresh":  # a new context per episode, the scene's own model
            r = offscreen_renderer(scene.model, size, size)
        elif kind == "rand-fresh":
            view = RandomizedView(scene, e, rp["trajectory"], rp["demo"])
            r = offscreen_renderer(view.model, size, size)
        elif kind == "grabber":
            grabber = grabber or FrameGrabber(size, size, rest)
            grabber.begin(scene)
            r = grabber.renderer
        elif kind == "rand-grabber":
            grabber = grabber or FrameGrabber(size, size, rest)
            grabber.begin(scene, e, rp["trajectory"], rp["demo"])
            r, view = grabber.renderer, grabber.template.copy  # its VisualCopy: sync(state), data
        elif kind == "coarse":  # "coarse:<cell>:<quality>": the clustered copy built once, kept with a grabber
            from rwsdk_export.render import CoarseView

            cell, quality = rest.split(":")
            if coarse is None:
                coarse, grabber = CoarseView(scene, float(cell)), FrameGrabber(size, size, quality)
            grabber.begin(coarse)
            r, view = grabber.renderer, coarse
        elif kind == "coarse-fresh":  # "coarse-fresh:<cell>:<quality>": a new clustered copy + renderer per episode
            from rwsdk_export.render import CoarseView

            cell, quality = rest.split(":")
            coarse = view = CoarseView(scene, float(cell))  # the clustered meshes are cached (lru) after the first
            r = make_renderer(view.model, size, size, quality)
        else:
            raise ValueError(name)
        setups.append(time.process_time() - c0)
        for d in states:
            frame = clock.frame(r, view, d, CAMERAS, opt)
            if e == 0:
                images.extend(im.copy() for im in frame)
        if kind.endswith("fresh"):
            c0 = time.process_time()
            r.close()
            setups[-1] += time.process_time() - c0
        if e == 0:
            first = np.stack(images)
    wall = time.perf_counter() - w0
    if grabber is not None:
        grabber.close()
    n_img = args.episodes * len(states) * len(CAMERAS)
    setup = sum(setups)
    cpu = setup + clock.update + clock.render
    later = setups[1:] or setups
    row = {
        "variant": name, "episodes": args.episodes, "frames": len(states), "images": n_img,
        "setup_cpu_s_per_episode": setup / args.episodes, "setup_first_s": setups[0],
        "setup_later_s": sum(later) / len(later), "update_ms_per_image": 1e3 * clock.update / n_img,
        "render_ms_per_image": 1e3 * clock.render / n_img, "cpu_s_per_episode": cpu / args.episodes,
        "images_per_cpu_s": n_img / cpu, "wall_s": wall,
        "frames_per_s_per_core": args.episodes * len(states) / cpu,  # a frame = one image of each camera
    }  # fmt: skip
    if coarse is not None:
        row["faces"] = list(coarse.faces)
    return row, first


def _line(arm: str, row: dict[str, Any]) -> str:
    text = f"{arm:12s} {row['variant']:20s} setup {row['setup_cpu_s_per_episode']:6.3f} s/ep"
    text += f"  update {row['update_ms_per_image']:5.2f}  render {row['render_ms_per_image']:7.2f} ms/img"
    text += f"  {row['frames_per_s_per_core']:7.1f} frames/s/core"
    text += f"  diff {row['diff']:5.2f}" if "diff" in row else ""
    return text + (f"  faces {row['faces'][0]} -> {row['faces'][1]}" if "faces" in row else "")


def _encode(frames: Any, fps: float) -> dict[str, float]:
    """CPU seconds of ffmpeg (children) to encode ``frames`` with each LeRobot codec, or {} without the exporter."""
    try:
        from rwsdk_export.lerobot_video import CODECS, encode_segment
    except ImportError:
        return {}
    out = {}
    with tempfile.TemporaryDirectory(prefix="rwsdk-render-scale-") as tmp:
        for codec in CODECS:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            try:
                encode_segment(Path(tmp) / f"{codec}.mp4", frames, fps, codec)
            except Exception as exc:  # an ffmpeg without that encoder: say so, keep the rest
                warnings.warn(f"encoder {codec}: {exc}", RuntimeWarning, stacklevel=2)
                continue
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            out[codec] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=list(ARMS))
    ap.add_argument("--episodes", type=int, default=3, help="episodes per variant (the first builds what is kept)")
    ap.add_argument("--frames", type=int, default=None, help="frames drawn per episode, spread over the replay (default: all)")
    ap.add_argument("--hora-frames", type=int, default=None, help="L of the extrapolation (default: the take's frames)")
    ap.add_argument("--size", type=int, default=128, help="square image edge [px]")
    ap.add_argument("--cells", nargs="*", type=float, default=[0.004, 0.01, 0.02], help="CoarseView grid cells [m]")
    ap.add_argument("--variants", nargs="*", default=None, help="subset of the variant names (default: all)")
    ap.add_argument("--gl", choices=("egl", "osmesa", "glfw"), default=None, help="MUJOCO_GL (default: egl unless set)")
    ap.add_argument("--json-out", type=Path, default=None)
    args = ap.parse_args()
    if "mujoco" in sys.modules:
        raise SystemExit("mujoco was imported before MUJOCO_GL could be set")
    os.environ["MUJOCO_GL"] = args.gl or os.environ.get("MUJOCO_GL", "egl")
    import mujoco
    import numpy as np

    import rwsdk
    from rwsdk.demo import sample_path

    try:
        import rwsdk_export.render

        coarse_ok = hasattr(rwsdk_export.render, "CoarseView")
    except ImportError:
        coarse_ok = False
    variants = ["fresh", "grabber:full", "grabber:fast", "grabber:flat"]
    variants += [f"coarse{k}:{c}:{q}" for c in args.cells for k in ("-fresh", "") for q in ("fast", "flat")] if coarse_ok else []
    variants += ["rand-fresh", "rand-grabber:full", "rand-grabber:fast", "rand-grabber:flat"]
    if args.variants:
        variants = [v for v in variants if v in args.variants]
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the take's mirrored-hand note, a crowded draw's left-out distractors
        demo = rwsdk.canonicalize(rwsdk.load_demo(sample_path()))[0]
        env = {"gl": os.environ["MUJOCO_GL"], "gl_renderer": _gl_strings(), "cpu": _cpu(), "cores": os.cpu_count(),
               "mujoco": mujoco.__version__, "python": platform.python_version(), "load_before": os.getloadavg()[0],
               "size": args.size, "cameras": list(CAMERAS), "take_frames": demo.num_frames}  # fmt: skip
        print(json.dumps(env))
        arms = []
        for arm in args.arms:
            rp = _replayed(arm, demo)
            fps = 1.0 / float(np.median(np.diff(rp["trajectory"].timestamps)))
            out: dict[str, Any] = {"arm": arm, "faces": _faces(rp["scene"].model), "frames": len(rp["states"]),
                                   "retarget_s": rp["retarget_s"], "replay_cpu_s": rp["replay_cpu_s"],
                                   "replay_success": bool(rp["report"].success), "variants": []}  # fmt: skip
            reference = None
            for v in variants:
                row, first = _run_variant(v, rp, args, opt)
                if v == "fresh":
                    reference = first
                elif reference is not None and not v.startswith("rand"):
                    row["diff"] = float(np.abs(first.astype(int) - reference).mean())
                out["variants"].append(row)
                print(_line(arm, row), flush=True)
                if v == "fresh":  # an episode-long stream per camera (ffmpeg's start is most of a short one's cost)
                    per_cam = first.reshape(-1, len(CAMERAS), *first.shape[1:])
                    length = args.hora_frames or demo.num_frames
                    per_cam = per_cam[np.arange(length) * len(per_cam) // length]  # drawn frames, each held in turn
                    enc = [_encode(np.ascontiguousarray(per_cam[:, i]), fps) for i in range(len(CAMERAS))]
                    out["encode_frames"] = int(per_cam.shape[0])
                    out["encode_cpu_s_per_episode"] = {c: sum(e.get(c, 0.0) for e in enc) for c in enc[0]}
                    print(f"{arm:12s} encode (both cameras) {out['encode_cpu_s_per_episode']}", flush=True)
            print(
                f"{arm:12s} faces {out['faces']}  retarget {out['retarget_s']:.1f} s  replay {out['replay_cpu_s']:.2f} CPU s",
                flush=True,
            )
            arms.append(out)
    summary = _extrapolate(arms, args.hora_frames or demo.num_frames)
    for line in summary["lines"]:
        print(line)
    if args.json_out is not None:
        args.json_out.write_text(json.dumps({"env": env | {"load_after": os.getloadavg()[0]}, "arms": arms,
                                             "hora": summary}, indent=1))  # fmt: skip


def _extrapolate(arms: list[dict[str, Any]], length: int) -> dict[str, Any]:
    """Core-hours of both cameras at HORA scale per variant (mean over arms), AV1 encoding included.

    ``new_scene``: every episode is a new scene (HORA's demos each have their own object, so a new compiled model):
    a fresh kind pays its later episodes' setup (caches warm), a grabber its first episode's (renderer, template).
    ``reused``: a grabber's later episodes (augmented copies and draws of one demo share a scene).
    """
    lines, hours = [], {}
    for v in [r["variant"] for r in arms[0]["variants"]]:
        rows = [(a, next(r for r in a["variants"] if r["variant"] == v)) for a in arms]
        cases = {"new_scene": [], "reused": []}
        for a, r in rows:
            images = length * len(CAMERAS) * (r["update_ms_per_image"] + r["render_ms_per_image"]) / 1e3
            enc = a.get("encode_cpu_s_per_episode", {}).get("av1", 0.0) * length / a.get("encode_frames", 1)
            fresh = "fresh" in r["variant"]
            cases["new_scene"].append(images + enc + (r["setup_later_s"] if fresh else r["setup_first_s"]))
            cases["reused"].append(images + enc + r["setup_later_s"])
        if v.startswith("coarse:"):  # its first episode clusters the meshes (once per worker): reused only
            del cases["new_scene"]
        if "fresh" in v:  # a new view and renderer every episode anyway
            del cases["reused"]
        hours[v] = {k: HORA_EPISODES * sum(c) / len(c) / 3600.0 for k, c in cases.items()}
        case = next(iter(cases))
        per_arm = ", ".join(f"{a['arm']} {c:.2f}" for (a, _), c in zip(rows, cases[case]))
        also = f" (scene reused: {hours[v]['reused']:.1f})" if len(cases) == 2 else ""
        lines.append(f"HORA {v:24s} {hours[v][case]:8.1f} core-hours, {case}{also}; CPU s/episode: {per_arm}")
    return {"episodes": HORA_EPISODES, "frames_per_episode": length, "target": TARGET_CORE_HOURS, "core_hours": hours,
            "lines": lines}  # fmt: skip


if __name__ == "__main__":
    main()
