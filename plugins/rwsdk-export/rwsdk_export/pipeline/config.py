"""``PIPELINE.toml``: the validated configuration of a batch run.

Example::

    [input]
    folder = "demos"              # relative to the TOML file
    pattern = "*.npz"
    reader = ""                   # reader plugin; empty: sniffed
    task = ""                     # optional: the task sentence of inputs whose reader gives none (a real take)
    [retarget]
    embodiments = ["panda", "ur5e"]   # names or groups such as "all-arms"
    retime = true                 # slow arms down where their joint velocity limits bind (default; as rwsdk replay)
    resolve_penetration = false   # move the hands out of the object meshes first (rwsdk-physical's penetration_resolver)
    estimator_options = { grasp_site = true }   # optional: options of the grasp estimator (arms; robowheel_grasp)
    [[augment]]
    name = "hand_mirror"
    options = { screw_threshold = 0.5 }
    [replay]
    simulator = "mujoco"
    mode = "auto"
    keep_failed = false           # also export episodes whose replay failed (flagged)
    [render]                      # optional: frames for the video features
    cameras = ["third_person"]
    width = 64
    height = 48
    randomize = 7                 # optional: visual randomization, base seed (or a table of options with seed)
    mesh_cell = 0.004             # optional [m]: render from a copy whose visual meshes are clustered on this grid
    quality = "fast"              # optional: "full" (default), "fast" (no multisampling), "flat" (no shadows either)
    [export]
    formats = ["npz", "hdf5", "lerobot"]
    out = "out"
    lerobot = { video_codec = "av1", data_files_size_in_mb = 100 }   # optional: options of one exporter
    [run]
    workers = 2
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError

SECTIONS = ("input", "retarget", "augment", "replay", "render", "export", "run")


@dataclass(frozen=True)
class PipelineConfig:
    """A parsed PIPELINE.toml; paths are absolute."""

    source: Path
    folder: Path
    pattern: str
    reader: str | None
    embodiments: tuple[str, ...]
    augment: tuple[tuple[str, dict[str, Any]], ...]
    simulator: str
    mode: str
    keep_failed: bool
    out: Path
    formats: tuple[str, ...]
    workers: int
    render: dict[str, Any] | None = None
    retime: bool = True
    resolve_penetration: bool = False
    estimator_options: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)
    export_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    task: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Picklable, JSON-ready form handed to the workers."""
        return {
            "folder": str(self.folder),
            "reader": self.reader,
            "task": self.task,
            "augment": [list(a) for a in self.augment],
            "simulator": self.simulator,
            "mode": self.mode,
            "keep_failed": self.keep_failed,
            "render": self.render,
            "retime": self.retime,
            "resolve_penetration": self.resolve_penetration,
            "estimator_options": dict(self.estimator_options),
        }


def _get(path: Path, table: dict[str, Any], key: str, kind: type | tuple[type, ...], default: Any = ...) -> Any:
    if key not in table:
        if default is ...:
            raise FileFormatError(path, f"missing key {key!r}")
        return default
    val = table[key]
    if not isinstance(val, kind) or (kind is int and isinstance(val, bool)):
        raise FileFormatError(path, f"key {key!r}: expected {getattr(kind, '__name__', kind)}, got {type(val).__name__} {val!r}")
    return val


def _randomize(path: Path, value: int | dict[str, Any] | None) -> int | dict[str, Any] | None:
    """``render.randomize`` checked against ``rwsdk_mujoco.randomize.VisualRandomization`` (a seed or its fields)."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise FileFormatError(path, f"key 'randomize': expected a seed (int) or a table, got {value!r}")
    from rwsdk_mujoco import VisualRandomization

    from rwsdk.errors import ValidationError

    try:
        VisualRandomization.of(value)
    except ValidationError as exc:
        raise FileFormatError(path, f"render.randomize: {exc}") from None
    return value


def _mesh_cell(path: Path, value: float | None) -> float | None:
    """``render.mesh_cell`` [m]: None, or a cell in (0, ``rwsdk_export.render.MAX_MESH_CELL``]."""
    from rwsdk_export.render import MAX_MESH_CELL

    if value is None:
        return None
    if isinstance(value, bool) or not 0 < value <= MAX_MESH_CELL:
        raise FileFormatError(path, f"key 'mesh_cell': expected a cell in (0, {MAX_MESH_CELL}] m, got {value!r}")
    return float(value)


def _quality(path: Path, value: str) -> str:
    """``render.quality``: one of ``rwsdk_mujoco.QUALITIES``."""
    from rwsdk_mujoco import QUALITIES

    if value not in QUALITIES:
        raise FileFormatError(path, f"key 'quality': expected one of {list(QUALITIES)}, got {value!r}")
    return value


def load_config(path: str | Path) -> PipelineConfig:
    """Parse and validate ``path``; FileFormatError naming the key for anything wrong."""
    from rwsdk.io.input_files import read_text
    from rwsdk.retargeting import expand_embodiments

    path = Path(path).resolve()
    try:  # a regular UTF-8 file of at most 16 MiB (a FIFO would block, a binary file was a UnicodeDecodeError)
        doc = tomllib.loads(read_text(path, 16 * 2**20))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise FileFormatError(path, f"not a readable TOML file: {exc}") from exc
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise FileFormatError(path, f"unknown sections {unknown}; known: {list(SECTIONS)}")
    base = path.parent
    inp = _get(path, doc, "input", dict)
    ret = _get(path, doc, "retarget", dict)
    rep = _get(path, doc, "replay", dict, {})
    exp = _get(path, doc, "export", dict)
    run = _get(path, doc, "run", dict, {})
    augs = []
    for i, a in enumerate(_get(path, doc, "augment", list, [])):
        if not isinstance(a, dict):
            raise FileFormatError(path, f"augment[{i}]: expected a table")
        augs.append((_get(path, a, "name", str), dict(_get(path, a, "options", dict, {}))))
    formats = tuple(_get(path, exp, "formats", list, ["npz"]))
    export_options = {}
    for key, value in exp.items():
        if isinstance(value, dict):
            if key not in formats:
                raise FileFormatError(path, f"export.{key}: options of a format that is not in export.formats {list(formats)}")
            export_options[key] = dict(value)
        elif key in formats:
            raise FileFormatError(path, f"export.{key}: expected a table of exporter options, got {type(value).__name__}")
    render = doc.get("render")
    if render is not None:
        render = {
            "cameras": tuple(_get(path, render, "cameras", list, ["third_person"])),
            "width": _get(path, render, "width", int, 64),
            "height": _get(path, render, "height", int, 48),
            "randomize": _randomize(path, _get(path, render, "randomize", (int, dict), None)),
            "mesh_cell": _mesh_cell(path, _get(path, render, "mesh_cell", (int, float), None)),
            "quality": _quality(path, _get(path, render, "quality", str, "full")),
        }
    if render is None and any(name == "visual" for name, _ in augs):
        raise FileFormatError(path, "augment 'visual' needs a [render] section (it changes rendered frames only)")
    workers = _get(path, run, "workers", int, 1)
    if workers < 1:
        raise FileFormatError(path, f"run.workers: expected >= 1, got {workers}")
    names = _get(path, ret, "embodiments", list)
    if not names:
        raise FileFormatError(path, "retarget.embodiments: expected at least one name")
    return PipelineConfig(
        source=path,
        folder=(base / _get(path, inp, "folder", str)).resolve(),
        pattern=_get(path, inp, "pattern", str, "*.npz"),
        reader=_get(path, inp, "reader", str, "") or None,
        task=_get(path, inp, "task", str, "").strip(),
        embodiments=tuple(expand_embodiments(names)),
        augment=tuple(augs),
        simulator=_get(path, rep, "simulator", str, "mujoco"),
        mode=_get(path, rep, "mode", str, "auto"),
        keep_failed=_get(path, rep, "keep_failed", bool, False),
        out=(base / _get(path, exp, "out", str)).resolve(),
        formats=formats,
        workers=workers,
        render=render,
        retime=_get(path, ret, "retime", bool, True),
        resolve_penetration=_get(path, ret, "resolve_penetration", bool, False),
        estimator_options=dict(_get(path, ret, "estimator_options", dict, {})),
        raw=doc,
        export_options=export_options,
    )
