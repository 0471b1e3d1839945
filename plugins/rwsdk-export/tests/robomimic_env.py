"""The isolated environment robomimic 0.3.0 runs in for the HDF5 compatibility test, built once and cached.

robomimic 0.3.0 pins old versions of everything (and robosuite, egl_probe, tensorboard, torchvision) that this
project's environment cannot hold, so it goes in a venv of its own: ``robomimic==0.3.0`` with ``--no-deps``, then
what its dataset, observation and environment modules import (torch, h5py, numpy, tqdm, termcolor, six). torch
is the CPU wheel 2.13.0; torchvision is left out (PyPI's torchvision needs CUDA's libraries beside a CPU torch),
so ``robomimic.utils.file_utils`` (which imports the models, hence torchvision) is not importable there: the test
uses ``robomimic.utils.dataset``, ``obs_utils`` and ``env_utils``, which is what loading and batching run.

Where: ``<rwsdk cache>/envs/robomimic-0.3.0-<key>``, built by rwsdk's isolated-environment helper
(:mod:`rwsdk.plugins.isolated_env`: key over the pins, the interpreter and the platform, marker file, lock, typed
errors). Measured here: about 30 s to build (every wheel from the local disk or pip's cache), 1.1 GB on disk.
"""

from __future__ import annotations

from pathlib import Path

from rwsdk.plugins.isolated_env import EnvSpec, PipInstall, ensure_environment

ROBOMIMIC = "robomimic==0.3.0"
PINS = ("torch==2.13.0", "h5py==3.16.0", "numpy==2.4.6", "tqdm==4.70.2", "termcolor==3.4.0", "six==1.17.0")
SPEC = EnvSpec(
    name="robomimic-0.3.0",
    # robomimic 0.3.0 is a source distribution; the rest is installed with its dependencies (torch's).
    installs=(PipInstall((ROBOMIMIC,), only_binary=False), PipInstall(PINS, no_deps=False, only_binary=False)),
    check="import robomimic, torch; from robomimic.utils.dataset import SequenceDataset; import robomimic.utils.env_utils; "
    "print(robomimic.__version__, torch.__version__)",
    check_fields=("robomimic", "torch"),
)


def ensure() -> Path:
    """The environment's interpreter, building the environment first when it is missing or half-made.

    Raises rwsdk.errors.IsolatedEnvironmentError with the step, command and pip's last lines when a step fails.
    """
    return ensure_environment(SPEC).python
