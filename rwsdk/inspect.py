"""A JSON-ready summary of a demo (what ``rwsdk inspect`` prints)."""

from __future__ import annotations

from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.core.validation import filled


def summarize(demo: HOIDemo) -> dict[str, Any]:
    """Frames, fps, duration, frame, hands with valid-frame counts, objects, body, provenance."""
    return {
        "frames": demo.num_frames,
        "fps": round(demo.fps, 6),
        "duration_s": round(demo.duration, 6),
        "frame": demo.frame,
        "task": demo.task,
        "hands": [{"side": h.side, "valid_frames": h.num_valid, "has_wrist_pose": h.wrist_pose is not None} for h in demo.hands],
        "objects": [
            {
                "name": o.name,
                "uid": o.uid,
                "valid_frames": int(filled(o.valid, "ObjectTrack.valid").sum()),
                "mesh": o.mesh if isinstance(o.mesh, str) else (None if o.mesh is None else "embedded"),
                "tags": list(o.tags),
            }
            for o in demo.objects
        ],
        "body": None
        if demo.body is None
        else {
            "joints": len(demo.body.joint_names),
            "skeleton": demo.body.skeleton,
            "valid_frames": int(filled(demo.body.valid, "BodyTrack.valid").sum()),
        },
        "segments": [vars(s) for s in demo.segments],
        "provenance": demo.provenance,
    }
