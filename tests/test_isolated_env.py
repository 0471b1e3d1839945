"""rwsdk.plugins.isolated_env: real venvs built by the real interpreter (no pip install needed: bare venvs), their
keys, markers, half-made rebuilds, the build lock across processes and the typed errors of each step."""

from __future__ import annotations

import json
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

from rwsdk.errors import EstimatorEnvironmentError, IsolatedEnvironmentError, RwsdkError
from rwsdk.plugins.isolated_env import (
    MARKER,
    EnvSpec,
    PipInstall,
    default_cache_dir,
    ensure_environment,
    env_dir_name,
    env_key,
    find_environment,
    find_python,
)

TAG = f"cp{sys.version_info[0]}{sys.version_info[1]}"
PLAT = sysconfig.get_platform()
# A bare venv (no installs: made --without-pip) whose check prints a fresh token, so two builds never agree.
BARE = EnvSpec(
    "bare-1.0", (), check="import sys, uuid; print(sys.version_info[0], uuid.uuid4().hex)", check_fields=("major", "token")
)


def test_key_hashes_sorted_pins_interpreter_platform_and_extra():
    pins = ("a==1", "b==2")
    k = env_key(pins, "cp311", "linux-x86_64")
    assert len(k) == 12 and int(k, 16) >= 0
    assert env_key(pins[::-1], "cp311", "linux-x86_64") == k  # order-free
    assert env_key(pins, "cp312", "linux-x86_64") != k
    assert env_key(pins, "cp311", "macosx-14-arm64") != k
    assert env_key(("a==1", "b==3"), "cp311", "linux-x86_64") != k
    assert env_key(pins, "cp311", "linux-x86_64", ("protocol=2",)) != k
    spec = EnvSpec("lib-1.0", (PipInstall(("a==1",)), PipInstall(("b==2",), no_deps=False)))
    assert spec.pins == pins and env_dir_name(spec, "cp311", "linux-x86_64") == f"lib-1.0-{k}"


def test_pip_install_command_flags():
    cmd = PipInstall(("x==1",)).command("/env/bin/python")
    assert cmd[:4] == ["/env/bin/python", "-m", "pip", "install"] and cmd[-1] == "x==1"
    assert "--no-deps" in cmd and "--only-binary=:all:" in cmd
    loose = PipInstall(("x==1",), no_deps=False, only_binary=False).command("py")
    assert "--no-deps" not in loose and "--only-binary=:all:" not in loose


def test_default_cache_dir_follows_xdg_cache_home(monkeypatch, tmp_path):
    if sys.platform in ("win32", "darwin"):
        pytest.skip("XDG_CACHE_HOME is the Linux rule")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "rwsdk" / "envs"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "rwsdk" / "envs"


def test_build_once_then_found_and_a_half_made_folder_is_rebuilt(tmp_path):
    assert find_environment(BARE, tmp_path) is None  # never builds
    env = ensure_environment(BARE, tmp_path)
    assert env.path == tmp_path / env_dir_name(BARE, TAG, PLAT) and env.python.is_file()
    record = json.loads((env.path / MARKER).read_text())
    assert record == env.record and record["major"] == str(sys.version_info[0]) and len(record["token"]) == 32
    assert record["python"] == TAG and record["platform"] == PLAT and record["pins"] == [] and record["disk_bytes"] > 0
    assert subprocess.run(
        [env.python, "-c", "import sys; print(sys.prefix)"], capture_output=True, text=True
    ).stdout.strip() == str(env.path)
    assert ensure_environment(BARE, tmp_path).record["token"] == record["token"]  # cached: not rebuilt
    assert find_environment(BARE, tmp_path).record["token"] == record["token"]
    (env.path / MARKER).unlink()  # as an interrupted build leaves it
    (env.path / "left-by-an-interrupted-build").write_text("x")
    assert find_environment(BARE, tmp_path) is None
    again = ensure_environment(BARE, tmp_path)
    assert again.record["token"] != record["token"] and not (env.path / "left-by-an-interrupted-build").exists()


def test_two_processes_build_it_once(tmp_path):
    """The lock: two processes asking at once get the same build (one token), never two builds in one folder."""
    script = textwrap.dedent(
        f"""
        import sys
        from rwsdk.plugins.isolated_env import EnvSpec, ensure_environment
        spec = EnvSpec({BARE.name!r}, (), check={BARE.check!r}, check_fields={BARE.check_fields!r})
        print(ensure_environment(spec, sys.argv[1]).record["token"])
        """
    )
    procs = [subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    tokens = [p.communicate(timeout=300)[0].strip() for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    assert tokens[0] == tokens[1] and len(tokens[0]) == 32
    assert json.loads((tmp_path / env_dir_name(BARE, TAG, PLAT) / MARKER).read_text())["token"] == tokens[0]


def test_a_failing_check_is_a_typed_error_with_its_output_and_leaves_no_marker(tmp_path):
    spec = EnvSpec("broken-1.0", (), check="import no_such_module_for_rwsdk_tests")
    with pytest.raises(IsolatedEnvironmentError) as info:
        ensure_environment(spec, tmp_path)
    err = info.value
    assert isinstance(err, RwsdkError) and not isinstance(err, EstimatorEnvironmentError)
    assert err.step == "check the new environment's imports" and err.returncode == 1
    assert err.command[1:3] == ["-I", "-c"] and "no_such_module_for_rwsdk_tests" in err.output_tail
    assert "ModuleNotFoundError" in str(err) and err.env_dir == str(tmp_path / env_dir_name(spec, TAG, PLAT))
    assert not (Path(err.env_dir) / MARKER).exists()


def test_the_spec_chooses_the_error_class(tmp_path):
    spec = EnvSpec("broken-1.0", (), check="raise SystemExit(3)", error=EstimatorEnvironmentError)
    with pytest.raises(EstimatorEnvironmentError) as info:
        ensure_environment(spec, tmp_path)
    assert info.value.returncode == 3 and "exited 3" in str(info.value)


def test_an_interpreter_outside_the_spec_is_refused_before_any_build(tmp_path):
    spec = EnvSpec("old-1.0", (), pythons=((2, 7),), python_note="its wheels are for 2.7 only")
    with pytest.raises(IsolatedEnvironmentError, match=r"needs CPython 2\.7 \(its wheels are for 2\.7 only\)") as info:
        ensure_environment(spec, tmp_path)
    assert info.value.step == "probe the base interpreter" and list(tmp_path.iterdir()) == []


def test_a_missing_base_interpreter_is_a_typed_error(tmp_path):
    with pytest.raises(IsolatedEnvironmentError, match="cannot run") as info:
        ensure_environment(BARE, tmp_path, base_python=tmp_path / "no-python-here")
    assert info.value.step == "probe the base interpreter" and info.value.returncode is None
    assert "exited" not in str(info.value)


def test_find_python_finds_this_interpreters_version_or_nothing():
    me = (sys.version_info[0], sys.version_info[1])
    found = find_python((me,))
    if found is not None:
        out = subprocess.run([found, "-c", "import sys; print(sys.version_info[:2])"], capture_output=True, text=True)
        assert out.stdout.strip() == str(me)
    assert find_python(((2, 1),)) is None
