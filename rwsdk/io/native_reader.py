"""The native format as a reader plugin, so ``load_demo`` and the CLI treat it like any other."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.io.native import HEADER_KEY, load_demo


class NativeReader:
    """Reads ``.npz`` files written by :func:`rwsdk.save`."""

    name = "native"

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        if not (path.is_file() and path.suffix == ".npz"):
            return False
        try:
            with zipfile.ZipFile(path) as z:
                return f"{HEADER_KEY}.npy" in z.namelist()
        except (OSError, zipfile.BadZipFile):
            return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        return load_demo(path)

    def describe(self) -> dict[str, str]:
        return {
            "format": "rwsdk native npz (schema rwsdk.hoidemo)",
            "quaternion_order": "wxyz (the SDK's own; poses are stored as 4x4 matrices)",
            "frame": "as recorded in the file header (camera, world or canonical)",
            "conversions": "none",
        }
