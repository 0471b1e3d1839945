"""The isolated environment robomimic 0.3.0 runs in for the HDF5 compatibility test, built once and cached.

robomimic 0.3.0 pins old versions of everything (and robosuite, egl_probe, tensorboard, torchvision) that this
project's environment cannot hold, so it goes in a venv of its own: ``robomimic==0.3.0`` with ``--no-deps``, then
what its dataset, observation and environment modules import (torch, h5py, numpy, tqdm, termcolor, six). torch
is the CPU wheel 2.13.0; torchvision is left out (PyPI's torchvision needs CUDA's libraries beside a CPU torch),
so ``robomimic.utils.file_utils`` (which imports the models, hence torchvision) is not importable there: the test
uses ``robomimic.utils.dataset``, ``obs_utils`` and ``env_utils``, which is what loading and batching run.

Where: ``<rwsdk cache>/envs/robomimic-0.3.0-<key>`` (the MediaPipe environment's cache folder), the key hashing the
pins and the interpreter. A folder without the marker file is a half-made build and is rebuilt. Measured here: about
30 s to build (every wheel from the local disk or pip's cache), 1.1 GB on disk.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROBOMIMIC = "robomimic==0.3.0"
PINS = ("torch==2.13.0", "h5py==3.16.0", "numpy==2.4.6", "tqdm==4.70.2", "termcolor==3.4.0", "six==1.17.0")
MARKER = "rwsdk-env.json"


def _cache_root() -> Path:
    """``$XDG_CACHE_HOME/rwsdk/envs`` (default ``~/.cache/rwsdk/envs``), where the MediaPipe environment lives too."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rwsdk" / "envs"


def env_dir() -> Path:
    key = hashlib.sha256(json.dumps([ROBOMIMIC, PINS, sys.version_info[:2], sys.platform]).encode()).hexdigest()[:12]
    return _cache_root() / f"robomimic-0.3.0-{key}"


def _python(d: Path) -> Path:
    return d / "bin" / "python"


def ensure() -> Path:
    """The environment's interpreter, building the environment first when it is missing or half-made.

    Raises RuntimeError with pip's last lines when a step fails.
    """
    import fcntl

    d = env_dir()
    if (d / MARKER).is_file():
        return _python(d)
    d.parent.mkdir(parents=True, exist_ok=True)
    with open(d.parent / f"{d.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another test process may be building it
        if (d / MARKER).is_file():
            return _python(d)
        shutil.rmtree(d, ignore_errors=True)
        steps = [
            [sys.executable, "-m", "venv", str(d)],
            [str(_python(d)), "-m", "pip", "install", "-q", "--no-deps", ROBOMIMIC],
            [str(_python(d)), "-m", "pip", "install", "-q", *PINS],
            [str(_python(d)), "-c", "from robomimic.utils.dataset import SequenceDataset; import robomimic.utils.env_utils"],
        ]
        for cmd in steps:
            proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=1800)
            if proc.returncode != 0:
                tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-12:])
                raise RuntimeError(f"building the robomimic environment: {cmd} exited {proc.returncode}:\n{tail}")
        tmp = d / f".{MARKER}.tmp{os.getpid()}"
        tmp.write_text(json.dumps({"robomimic": ROBOMIMIC, "pins": PINS}))
        os.replace(tmp, d / MARKER)
    return _python(d)
