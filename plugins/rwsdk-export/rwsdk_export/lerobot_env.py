"""The isolated environment LeRobot 0.6.1 runs in, built once and cached, to load an export with LeRobot itself.

``lerobot==0.6.1`` needs Python >= 3.12, torch < 2.12 and numpy < 2.3, none of which rwsdk's own environment holds
(Python 3.11, the CPU torch 2.13.0 wheel of this machine, numpy 2.3.5), so the check runs in a venv of its own and
talks to this process through files (:mod:`rwsdk_export.lerobot_worker`, which never imports rwsdk).

What: :data:`PINS`, the exact closure pip resolved for ``lerobot[dataset]==0.6.1`` on CPython 3.12 / x86_64 Linux,
installed with ``--no-deps --only-binary=:all:`` (these wheels and nothing else). PyPI's torch for x86_64 Linux is a
CUDA build: torch 2.11.0 (531 MB) imports only beside its NVIDIA libraries (``libcudnn.so.9`` is loaded by
``torch._C`` even without a GPU), so they are in the set. Measured on this 2-core machine: 1.95 GB downloaded,
5.4 GB on disk, 70 s to build from PyPI (41 s without the NVIDIA wheels, which then fail to import), 3 s to import
``lerobot.datasets``.

Where: ``<cache_dir>/lerobot-0.6.1-<key>``, built by rwsdk's isolated-environment helper
(:mod:`rwsdk.plugins.isolated_env`, :func:`spec`) in the folder every rwsdk environment is cached in
(``$XDG_CACHE_HOME/rwsdk/envs`` or ``~/.cache/rwsdk/envs``); the key hashes the pins, the interpreter and the
platform. A folder without the marker file ``rwsdk-env.json`` is a half-made build and is rebuilt; a lock file
keeps two processes from building it at once. Any failing step raises
:class:`rwsdk.errors.IsolatedEnvironmentError` naming the step, the command, its exit status and its last lines.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from rwsdk.errors import IsolatedEnvironmentError
from rwsdk.plugins import isolated_env
from rwsdk.plugins.isolated_env import EnvSpec, IsolatedEnvironment, PipInstall, default_cache_dir, output_tail

LEROBOT_VERSION = "0.6.1"
PYTHON = (3, 12)
"""The interpreter version the pins were resolved for (lerobot 0.6.1 needs >= 3.12)."""

PINS: tuple[str, ...] = (
    "Farama-Notifications==0.0.6",
    "Jinja2==3.1.6",
    "MarkupSafe==3.0.4",
    "PyYAML==6.0.5",
    "aiohappyeyeballs==2.7.1",
    "aiohttp==3.14.5",
    "aiosignal==1.4.0",
    "anyio==4.16.0",
    "attrs==26.1.0",
    "av==15.1.0",
    "certifi==2026.10.19.post1",
    "charset-normalizer==3.5.3",
    "click==8.5.1",
    "cloudpickle==3.1.3",
    "cmake==4.1.3",
    "cuda-bindings==13.5.1",
    "cuda-pathfinder==1.10.2",
    "cuda-toolkit==13.0.2",
    "datasets==4.8.5",
    "dill==0.4.1",
    "draccus==0.11.6",
    "einops==0.8.2",
    "filelock==4.7.0",
    "frozenlist==1.8.0",
    "fsspec==2026.2.0",
    "gymnasium==1.4.0",
    "h11==0.16.0",
    "hf-xet==1.8.2",
    "httpcore==1.0.9",
    "httpx==0.29.0",
    "huggingface_hub==1.33.0",
    "idna==3.22",
    "jsonlines==4.0.0",
    "lerobot==0.6.1",
    "mergedeep==1.3.4",
    "mpmath==1.3.0",
    "multidict==7.2.1",
    "multiprocess==0.70.19",
    "mypy_extensions==1.2.0",
    "networkx==3.7",
    "numpy==2.2.6",
    "nvidia-cublas==13.1.0.3",
    "nvidia-cuda-cupti==13.0.85",
    "nvidia-cuda-nvrtc==13.0.88",
    "nvidia-cuda-runtime==13.0.96",
    "nvidia-cudnn-cu13==9.19.0.56",
    "nvidia-cufft==12.0.0.61",
    "nvidia-cufile==1.15.1.6",
    "nvidia-curand==10.4.0.35",
    "nvidia-cusolver==12.0.4.66",
    "nvidia-cusparse==12.6.3.3",
    "nvidia-cusparselt-cu13==0.8.0",
    "nvidia-nccl-cu13==2.28.9",
    "nvidia-nvjitlink==13.0.88",
    "nvidia-nvshmem-cu13==3.4.5",
    "nvidia-nvtx==13.0.85",
    "opencv-python-headless==4.13.0.92",
    "packaging==25.0",
    "pandas==2.3.3",
    "pillow==12.3.0",
    "propcache==0.5.4",
    "pyarrow==27.0.0",
    "python-dateutil==4.0.0",
    "pytz==2026.6",
    "requests==2.34.2",
    "safetensors==0.8.0",
    "setuptools==81.0.0",
    "sympy==1.14.0",
    "termcolor==3.4.0",
    "toml==0.10.2",
    "torch==2.11.0",
    "torchcodec==0.11.1",
    "torchvision==0.26.0",
    "tqdm==4.70.2",
    "triton==3.6.0",
    "typing-inspect==0.9.0",
    "typing_extensions==4.16.0",
    "tzdata==2026.6",
    "urllib3==2.8.1",
    "xxhash==4.1.0",
    "yarl==1.25.1",
)
"""Exact requirement lines: ``lerobot[dataset]==0.6.1`` and its resolved closure (CPython 3.12, x86_64 Linux)."""

_CHECK = (
    "import lerobot, torch, av; from lerobot.datasets.lerobot_dataset import LeRobotDataset; "
    "print(lerobot.__version__, torch.__version__, av.__version__)"
)

LeRobotEnvironment = IsolatedEnvironment
"""A ready environment: its directory, interpreter and the marker's record."""


def spec(pins: tuple[str, ...] = PINS) -> EnvSpec:
    """The environment of ``pins`` (default :data:`PINS`): one ``--no-deps`` wheel install on CPython 3.12, checked by
    importing ``LeRobotDataset``."""
    return EnvSpec(
        name=f"lerobot-{LEROBOT_VERSION}",
        installs=(PipInstall(tuple(pins)),),
        check=_CHECK,
        check_fields=("lerobot", "torch", "av"),
        pythons=(PYTHON,),
        python_note=f"the pins of lerobot {LEROBOT_VERSION} are resolved for it",
    )


def find_base_python() -> str | None:
    """A CPython 3.12 interpreter: ``python3.12`` on PATH or in pyenv's versions folder; None when there is none."""
    return isolated_env.find_python((PYTHON,))


def env_key(python_tag: str, platform_tag: str, pins: tuple[str, ...] = PINS) -> str:
    """12 hex digits of SHA-256 over the sorted pins, the interpreter tag (``cp312``) and the platform."""
    return isolated_env.env_key(pins, python_tag, platform_tag)


def ensure_environment(
    cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None, pins: tuple[str, ...] = PINS
) -> LeRobotEnvironment:
    """The ready environment, built first when it is missing or half-made (needs PyPI; see the module docstring).

    Args:
        cache_dir: directory holding rwsdk environments (default :func:`default_cache_dir`).
        base_python: a CPython 3.12 interpreter the venv is made from (default :func:`find_base_python`).
        pins: exact requirement lines (default :data:`PINS`).
    """
    base = str(base_python) if base_python is not None else find_base_python()
    if base is None:
        root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        raise IsolatedEnvironmentError(
            root, "find a Python 3.12", f"no python{PYTHON[0]}.{PYTHON[1]} on PATH or under pyenv; pass base_python="
        )
    return isolated_env.ensure_environment(spec(pins), cache_dir, base)


WORKER = Path(__file__).with_name("lerobot_worker.py")
LOAD_TIMEOUT_S = 900


@dataclass(frozen=True)
class LeRobotLoad:
    """What LeRobot itself read from a dataset (:mod:`rwsdk_export.lerobot_worker`).

    Attributes:
        report: LeRobot's metadata view, the video backend, the warnings it logged and the items that failed
            (``errors``: index and error).
        items: each item key stacked over the dataset (``observation.images.*`` as (N, H, W, 3) uint8, ``task`` the
            sentences, ``_index`` the item indices that loaded).
    """

    report: dict
    items: dict


def load_with_lerobot(
    root: str | os.PathLike,
    backend: str | None = None,
    env: LeRobotEnvironment | None = None,
    timeout: float = LOAD_TIMEOUT_S,
    stride: int = 1,
) -> LeRobotLoad:
    """Open ``root`` with ``LeRobotDataset`` in the isolated environment and read every item (every video frame).

    Args:
        root: a dataset folder written by the ``lerobot`` exporter.
        backend: LeRobot's ``video_backend`` (``"pyav"``, ``"torchcodec"``); None: LeRobot's default.
        env: the environment (default :func:`ensure_environment`, built on first use).
        stride: read every ``stride``-th item only (1: every item, so every frame is decoded).

    Raises:
        IsolatedEnvironmentError: the worker failed (LeRobot refused the dataset: its traceback's last lines).
    """
    import tempfile

    import numpy as np

    env = env or ensure_environment()
    with tempfile.TemporaryDirectory(prefix="rwsdk-lerobot-") as tmp:
        out = Path(tmp) / "out"
        cmd = [str(env.python), "-I", str(WORKER), str(Path(root).resolve()), str(out), backend or "default", str(int(stride))]
        environ = dict(os.environ, HF_HUB_OFFLINE="1", HF_HOME=str(Path(tmp) / "hf"), HF_DATASETS_CACHE=str(Path(tmp) / "hf"))
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL, env=environ)
        except subprocess.TimeoutExpired:
            raise IsolatedEnvironmentError(
                env.path, "load the dataset with LeRobot", f"timed out after {timeout:g} s", cmd
            ) from None
        if proc.returncode != 0:
            raise IsolatedEnvironmentError(
                env.path, "load the dataset with LeRobot", "LeRobot failed", cmd, proc.returncode, output_tail(proc.stderr)
            )
        report = json.loads((out / "report.json").read_text())
        with np.load(out / "items.npz") as z:
            items = {k: z[k] for k in z.files}
    return LeRobotLoad(report, items)


def main(argv: list[str] | None = None) -> int:
    """``python -m rwsdk_export.lerobot_env DATASET [--backend pyav|torchcodec]``: load with LeRobot, print a summary;
    exit 1 when an item fails to load or LeRobot warns about unknown fields."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m rwsdk_export.lerobot_env", description=main.__doc__)
    p.add_argument("dataset", type=Path)
    p.add_argument("--backend", default=None, help="LeRobot's video_backend (default: LeRobot's choice)")
    a = p.parse_args(argv)
    rep = load_with_lerobot(a.dataset, a.backend).report
    unknown = [w for w in rep["warnings"] if "Unknown fields" in w]
    keys = ("lerobot", "video_backend", "fps", "total_episodes", "total_frames", "len", "tasks")
    print(json.dumps({k: rep[k] for k in keys} | {"failed_items": len(rep["errors"]), "unknown_fields": unknown}, indent=1))
    for e in rep["errors"][:5]:
        print(f"item {e['index']}: {e['error'].splitlines()[0]}", file=sys.stderr)
    return 1 if rep["errors"] or unknown else 0


if __name__ == "__main__":
    sys.exit(main())
