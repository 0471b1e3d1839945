"""The demo: everything recorded about one human hand-object interaction."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import FRAMES
from rwsdk.core.body import BodyTrack
from rwsdk.core.hand import HandTrack
from rwsdk.core.object import ObjectTrack
from rwsdk.core.validation import as_array, check_choice, check_finite, check_poses, check_timestamps
from rwsdk.errors import TimestampError, ValidationError

SEGMENT_LABELS = ("hold", "open", "contact", "approach")


@dataclass(frozen=True)
class Segment:
    """A labelled frame interval ``[start, end)`` of a demo.

    ``label`` is one of ``hold`` (object held by ``hand``), ``open``, ``contact`` or ``approach``.
    """

    label: str
    start: int
    end: int
    hand: str | None = None
    object: str | None = None

    def __post_init__(self) -> None:
        check_choice("Segment.label", self.label, SEGMENT_LABELS)
        if not (0 <= self.start < self.end):
            raise ValidationError("Segment", "0 <= start < end", f"start={self.start}, end={self.end}")


@dataclass(frozen=True, eq=False)
class Camera:
    """Pinhole camera of a demo.

    Attributes:
        intrinsics: (3, 3) K matrix [px].
        T_world_camera: (4, 4) fixed, or (T, 4, 4) per-frame camera-to-world poses; None when the
            camera's placement in the world is unknown.
        width, height: image size [px], when known.
    """

    intrinsics: NDArray[np.float64] | None = None
    T_world_camera: NDArray[np.float64] | None = None
    width: int | None = None
    height: int | None = None

    def __post_init__(self) -> None:
        if self.intrinsics is not None:
            K = as_array("Camera.intrinsics", self.intrinsics, (3, 3))
            check_finite("Camera.intrinsics", K)
            object.__setattr__(self, "intrinsics", K)
        if self.T_world_camera is not None:
            T = np.asarray(self.T_world_camera, dtype=float)
            T = as_array("Camera.T_world_camera", T, (None, 4, 4) if T.ndim == 3 else (4, 4))
            check_poses("Camera.T_world_camera", T)
            object.__setattr__(self, "T_world_camera", T)


@dataclass(frozen=True, eq=False)
class HOIDemo:
    """One demo: T aligned frames of hands, objects and optionally a body, all in one ``frame``.

    Attributes:
        timestamps: (T,) [s], strictly increasing; every track shares them exactly.
        hands: at most one :class:`HandTrack` per side.
        objects: :class:`ObjectTrack` with unique names.
        body: optional :class:`BodyTrack`.
        camera: optional :class:`Camera`.
        segments: labelled intervals (hold / open / contact / approach).
        task: free-text task description.
        frame: ``"camera"``, ``"world"`` or ``"canonical"``; the frame of every pose and point.
        T_canonical_world: (4, 4), set exactly when ``frame == "canonical"``: the transform that
            took the world-frame demo to the canonical frame, so it can be undone.
        provenance: source, reader, licence and a list of ``conversions`` the reader applied.
    """

    timestamps: NDArray[np.float64]
    hands: tuple[HandTrack, ...] = ()
    objects: tuple[ObjectTrack, ...] = ()
    body: BodyTrack | None = None
    camera: Camera | None = None
    segments: tuple[Segment, ...] = ()
    task: str = ""
    frame: str = "world"
    T_canonical_world: NDArray[np.float64] | None = None
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = as_array("HOIDemo.timestamps", self.timestamps, (None,))
        check_timestamps("HOIDemo.timestamps", t)
        if len(t) == 0:
            raise ValidationError("HOIDemo.timestamps", "at least one frame", "0 frames")
        object.__setattr__(self, "timestamps", t)
        check_choice("HOIDemo.frame", self.frame, FRAMES)
        hands = tuple(self.hands)
        sides = [h.side for h in hands]
        if len(set(sides)) != len(sides):
            raise ValidationError("HOIDemo.hands", "at most one track per side", f"sides {sides}")
        objects = tuple(self.objects)
        names = [o.name for o in objects]
        if len(set(names)) != len(names):
            raise ValidationError("HOIDemo.objects", "unique object names", f"names {names}")
        tracks: list[tuple[str, NDArray]] = [(f"HandTrack({h.side})", h.timestamps) for h in hands]
        tracks += [(f"ObjectTrack({o.name})", o.timestamps) for o in objects]
        if self.body is not None:
            tracks.append(("BodyTrack", self.body.timestamps))
        for label, ts in tracks:
            if len(ts) != len(t) or not np.array_equal(ts, t):
                raise TimestampError(f"{label}.timestamps", f"the demo's {len(t)} timestamps", f"{len(ts)} other timestamps")
        segs = tuple(self.segments)
        for s in segs:
            if s.end > len(t):
                raise ValidationError("HOIDemo.segments", f"end <= {len(t)} frames", f"{s}")
            if s.hand is not None and s.hand not in sides:
                raise ValidationError("HOIDemo.segments", f"a hand among {sides}", f"{s.hand!r}")
            if s.object is not None and s.object not in names:
                raise ValidationError("HOIDemo.segments", f"an object among {names}", f"{s.object!r}")
        if (self.frame == "canonical") != (self.T_canonical_world is not None):
            raise ValidationError(
                "HOIDemo.T_canonical_world",
                "set exactly when frame == 'canonical'",
                f"frame={self.frame!r}, T_canonical_world={'set' if self.T_canonical_world is not None else 'None'}",
            )
        if self.T_canonical_world is not None:
            T = as_array("HOIDemo.T_canonical_world", self.T_canonical_world, (4, 4))
            check_poses("HOIDemo.T_canonical_world", T)
            object.__setattr__(self, "T_canonical_world", T)
        object.__setattr__(self, "hands", hands)
        object.__setattr__(self, "objects", objects)
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "provenance", dict(self.provenance))

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)

    @property
    def duration(self) -> float:
        """[s] from first to last frame."""
        return float(self.timestamps[-1] - self.timestamps[0])

    @property
    def fps(self) -> float:
        """Mean frame rate [Hz] (0.0 for a single frame)."""
        return (self.num_frames - 1) / self.duration if self.num_frames > 1 and self.duration > 0 else 0.0

    def hand(self, side: str) -> HandTrack:
        """The track of ``side``; raises ValidationError naming the sides present."""
        for h in self.hands:
            if h.side == side:
                return h
        raise ValidationError("HOIDemo.hands", f"a {side!r} hand", f"sides {[h.side for h in self.hands]}")

    def object(self, name: str) -> ObjectTrack:
        for o in self.objects:
            if o.name == name:
                return o
        raise ValidationError("HOIDemo.objects", f"an object named {name!r}", f"{[o.name for o in self.objects]}")

    def replace(self, **changes: Any) -> HOIDemo:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
