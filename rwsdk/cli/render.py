"""``rwsdk render TRAJ --out video.mp4``: replay a saved trajectory in a simulator and write an MP4.

Panels, left to right: the human demo (hand keypoints + object, with ``--demo``), the third-person
view and the wrist view (a humanoid's: third-person and side). The trajectory's own objects (a native file
keeps them: ``RobotTrajectory.objects``) are drawn where it carries them, with or without ``--demo``.
Rendering is offscreen (``--gl egl`` or ``osmesa``, MuJoCo's ``MUJOCO_GL``).
``--randomize SEED`` renders the robot panels with seeded visual randomization (``rwsdk_mujoco.randomize``:
textures, lights, distractors, camera jitter); the replay itself is unchanged.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``render`` sub-command to argparse sub-parsers ``sub``."""
    p = sub.add_parser("render", help="replay a trajectory offscreen and write an MP4 video")
    p.add_argument("trajectory", type=Path, help="native trajectory file (.npz, from rwsdk retarget --out)")
    p.add_argument("--out", "-o", type=Path, required=True, help="output video (.mp4)")
    p.add_argument("--demo", type=Path, default=None,
                   help="the demo it was retargeted from (demo panel; its objects where the trajectory has none)")  # fmt: skip
    p.add_argument("--reader", default=None, help="reader plugin for --demo (default: sniffed)")
    p.add_argument("--simulator", default="mujoco", help="simulator plugin (default mujoco)")
    p.add_argument("--mode", default="auto", help="simulator mode (mujoco: auto, physics, weld, kinematic)")
    p.add_argument("--gl", default="egl", choices=("egl", "osmesa"), help="offscreen OpenGL backend (default egl)")
    p.add_argument("--width", type=int, default=320, help="panel width [px], a multiple of 16")
    p.add_argument("--height", type=int, default=240, help="panel height [px], a multiple of 16")
    p.add_argument("--randomize", type=int, default=None, metavar="SEED",
                   help="visual randomization seed: textures, lights, distractors, camera jitter (visual only)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the replay report as JSON")
    p.set_defaults(func=cmd_render)


MAX_RENDER_SECONDS = 3600.0
"""Longest trajectory [s] rendered (timestamps 1e6 s apart gave a 261-byte MP4 with no video stream)."""
LIMIT_TOL = 1e-3
"""How far [rad or m] a joint may sit outside the embodiment's limits (rounding) before the trajectory is refused."""


def check_renderable(traj: Any, emb: Any) -> None:
    """Refuse a trajectory no robot could play (issue 22): no frame, non-finite or out-of-limit joints, a gripper
    command outside [0, 1], or longer than :data:`MAX_RENDER_SECONDS`. A render of it would report success.

    Raises:
        ValidationError: naming the field, the first frame and the value.
    """
    import numpy as np

    from rwsdk.errors import ValidationError
    from rwsdk.plugins import has_capability

    if traj.num_frames < 1:
        raise ValidationError("trajectory", "at least one frame", "0 frames")
    q = np.asarray(traj.q, dtype=float)
    bad = np.argwhere(~np.isfinite(q))
    if bad.size:
        raise ValidationError("trajectory.q", "finite joint values", f"{float(q[tuple(bad[0])])!r}", int(bad[0][0]))
    if has_capability(emb, "joint_limits"):
        lo, hi = (np.asarray(a, dtype=float) for a in emb.joint_limits())
        n = lo.shape[0] if lo.ndim == 1 and lo.shape == hi.shape else 0
        if 0 < n <= q.shape[1]:  # the limits cover the first n columns (an arm's gripper columns follow them)
            out = np.argwhere((q[:, :n] < lo - LIMIT_TOL) | (q[:, :n] > hi + LIMIT_TOL))
            if out.size:
                t, j = (int(i) for i in out[0])
                name = traj.joint_names[j] if j < len(traj.joint_names) else str(j)
                raise ValidationError(f"trajectory.q[{name}]", f"within [{lo[j]:.4g}, {hi[j]:.4g}]", f"{float(q[t, j])!r}", t)
    if traj.gripper is not None:
        g = np.asarray(traj.gripper, dtype=float)
        out = np.flatnonzero(~((g >= 0.0) & (g <= 1.0)))
        if out.size:
            raise ValidationError("trajectory.gripper", "a command in [0, 1] (0 open)", f"{float(g[out[0]])!r}", int(out[0]))
    ts = np.asarray(traj.timestamps, dtype=float)
    if ts.size and float(ts[-1] - ts[0]) > MAX_RENDER_SECONDS:
        span = float(ts[-1] - ts[0])
        raise ValidationError("trajectory.timestamps", f"a span of at most {MAX_RENDER_SECONDS:g} s to render", f"{span:g} s")


def _set_gl(backend: str) -> None:
    from rwsdk.errors import ValidationError

    current = os.environ.get("MUJOCO_GL")
    if "mujoco" in sys.modules and current != backend:
        raise ValidationError(
            "--gl", f"{backend!r} set before mujoco is imported", f"mujoco already imported with MUJOCO_GL={current!r}"
        )
    os.environ["MUJOCO_GL"] = backend
    if backend == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def cmd_render(args: argparse.Namespace) -> int:
    """Render ``args.trajectory`` to ``args.out``; prints the path and the replay outcome."""
    from rwsdk.canonical import canonicalize
    from rwsdk.errors import ValidationError
    from rwsdk.io.native import load_trajectory
    from rwsdk.loading import load_demo
    from rwsdk.plugins import has_capability
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import get_embodiment

    if args.out.suffix.lower() != ".mp4":
        raise ValidationError("--out", "a path ending in .mp4", str(args.out))
    if args.out.is_dir():
        raise ValidationError("--out", "a video file path (not an existing folder)", f"{args.out} is a folder")
    if args.randomize is not None and args.randomize < 0:
        raise ValidationError("--randomize", "a seed >= 0", str(args.randomize))
    _set_gl(args.gl)
    traj = load_trajectory(args.trajectory)
    demo = None
    if args.demo is not None:
        demo = load_demo(args.demo, reader=args.reader)
        demo = demo if demo.frame == "canonical" else canonicalize(demo)[0]
    sim = get_plugin("simulator", args.simulator)
    if not has_capability(sim, "render"):
        raise ValidationError(f"--simulator {args.simulator}", "a simulator plugin declaring the 'render' capability", "none")
    emb = get_embodiment(traj.embodiment)
    check_renderable(traj, emb)
    opts = dict(width=args.width, height=args.height, mode=args.mode, progress=not args.no_progress)
    if args.randomize is not None:
        opts["randomize"] = args.randomize
    path, report = sim.render(emb, traj, demo, args.out, **opts)
    doc = {"out": str(path), "report": report.to_dict() if hasattr(report, "to_dict") else report}
    if args.json:
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        r = doc["report"]
        print(f"wrote {path} ({traj.num_frames} frames, {r.get('mode')} replay, success={r.get('success')})")
    return 0
