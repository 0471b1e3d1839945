"""The isolated environment manager: keys, markers, half-made environments, typed errors."""

from __future__ import annotations

import json
import sys

import pytest
from rwsdk_mediapipe import PINS, ensure_environment
from rwsdk_mediapipe.isolated_env import MARKER, default_cache_dir, env_python
from rwsdk_mediapipe.pins import env_key, env_name

from rwsdk.errors import EstimatorEnvironmentError


def test_env_name_hashes_pins_interpreter_and_platform():
    base = env_name("cp311", "linux-x86_64")
    assert base.startswith("mediapipe-0.10.21-") and len(base) == len("mediapipe-0.10.21-") + 12
    assert env_key("cp311", "linux-x86_64", PINS[::-1]) == env_key("cp311", "linux-x86_64")  # order-free
    assert env_name("cp312", "linux-x86_64") != base
    assert env_name("cp311", "macosx-14-arm64") != base
    assert env_name("cp311", "linux-x86_64", PINS[:-1] + ("pycparser==2.22",)) != base
    # the name environments had before rwsdk.plugins.isolated_env built them: those are found, not rebuilt
    assert base == "mediapipe-0.10.21-861e469034d9"


def test_pins_are_exact_and_keep_numpy_below_2():
    assert all(p.count("==") == 1 for p in PINS)
    pinned = dict(p.split("==") for p in PINS)
    assert pinned["mediapipe"] == "0.10.21"
    assert int(pinned["numpy"].split(".")[0]) == 1


def test_default_cache_dir_is_per_user_rwsdk_envs():
    d = default_cache_dir()
    assert d.parts[-2:] == ("rwsdk", "envs")


def test_the_session_env_is_marked_and_matches_the_pins(mp_env):
    record = json.loads((mp_env.path / MARKER).read_text())
    assert record["pins"] == list(PINS)
    assert record["mediapipe"] == "0.10.21" and record["numpy"].startswith("1.26.")
    assert mp_env.python == env_python(mp_env.path) and mp_env.python.exists()
    again = ensure_environment()  # cached: the marker is found, nothing is rebuilt
    assert again.path == mp_env.path and again.record["created"] == record["created"]


def test_failing_pip_install_raises_typed_error_and_half_made_env_is_rebuilt(tmp_path):
    bad = ("rwsdk-no-such-package-for-tests==0.0.1",)
    with pytest.raises(EstimatorEnvironmentError) as info:
        ensure_environment(cache_dir=tmp_path, pins=bad)
    err = info.value
    assert err.step == "pip install the pinned packages"
    assert err.command[1:4] == ["-m", "pip", "install"] and bad[0] in err.command
    assert err.returncode not in (None, 0)
    assert "rwsdk-no-such-package-for-tests" in err.output_tail
    assert "pip install" in str(err)
    env_dir = tmp_path / env_name(*_tags(), bad)
    assert env_dir.is_dir() and not (env_dir / MARKER).exists()  # half-made: no marker
    sentinel = env_dir / "left-by-an-interrupted-build"
    sentinel.write_text("x")
    with pytest.raises(EstimatorEnvironmentError):
        ensure_environment(cache_dir=tmp_path, pins=bad)
    assert not sentinel.exists()  # the half-made directory was deleted before the rebuild


def test_missing_base_interpreter_is_a_typed_error(tmp_path):
    with pytest.raises(EstimatorEnvironmentError, match="cannot run") as info:
        ensure_environment(cache_dir=tmp_path, base_python=tmp_path / "no-python-here")
    assert info.value.step == "probe the base interpreter"


def _tags() -> tuple[str, str]:
    import sysconfig

    return f"cp{sys.version_info[0]}{sys.version_info[1]}", sysconfig.get_platform()


def test_worker_imports_only_what_the_isolated_env_has():
    import ast

    from rwsdk_mediapipe.runner import WORKER

    tree = ast.parse(WORKER.read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert names == {"json", "sys", "cv2", "mediapipe", "numpy"}  # never rwsdk: it lives in the other environment
