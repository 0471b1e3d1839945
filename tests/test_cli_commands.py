"""Sub-commands contributed by plugins (``rwsdk.commands`` entry points), found through the registry only."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rwsdk.cli.main import main
from rwsdk.plugins import Registry

COMMANDS = """
class Hello:
    name = "hello"
    help = "greet someone (a test command plugin)"

    def add_arguments(self, parser):
        parser.add_argument("--who", default="world")

    def run(self, args):
        print(f"hello {args.who}")
        return 7 if args.who == "seven" else 0


class BadArguments(Hello):
    name = "badargs"

    def add_arguments(self, parser):
        raise KeyError("no such option table")


class Nameless(Hello):
    name = "nameless"
    help = ""


class Check(Hello):
    name = "check"
"""


def make_dist(site: Path, dist: str, modules: dict[str, str], commands: dict[str, str]) -> Path:
    """A distribution with ``modules`` and ``rwsdk.commands`` entry points, written into ``site``."""
    for mod, src in modules.items():
        (site / f"{mod}.py").write_text(textwrap.dedent(src))
    info = site / f"{dist.replace('-', '_')}-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1.0\n")
    eps = "\n".join(f"{k} = {v}" for k, v in commands.items())
    (info / "entry_points.txt").write_text(f"[rwsdk.commands]\n{eps}\n")
    return site


@pytest.fixture
def site(tmp_path: Path) -> Path:
    return make_dist(
        tmp_path,
        "rwtest-commands",
        {"rwtest_commands": COMMANDS, "rwtest_crash": "raise RuntimeError('cannot start')\n"},
        {
            "hello": "rwtest_commands:Hello",
            "badargs": "rwtest_commands:BadArguments",
            "nameless": "rwtest_commands:Nameless",
            "crash": "rwtest_crash:Command",
        },
    )


def rwsdk(site: Path, *args: str) -> subprocess.CompletedProcess:
    """``python -m rwsdk ARGS`` in a fresh process that has ``site`` on its path (so its entry points are installed)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), *filter(None, [os.environ.get("PYTHONPATH")])])}
    return subprocess.run([sys.executable, "-m", "rwsdk", *args], capture_output=True, text=True, timeout=120, env=env)


def test_a_command_plugin_is_found_through_its_entry_point(site: Path) -> None:
    proc = rwsdk(site, "hello", "--who", "seven")
    assert (proc.returncode, proc.stdout) == (7, "hello seven\n"), proc.stderr
    listing = rwsdk(site, "--help").stdout
    assert "greet someone (a test command plugin)" in listing
    for first_party in ("run", "view"):  # rwsdk-export and rwsdk-viewer contribute theirs the same way
        assert f"\n    {first_party} " in listing


def test_a_broken_command_plugin_is_reported_and_the_others_still_work(site: Path) -> None:
    for name, reason in [
        ("crash", "RuntimeError: cannot start"),
        ("badargs", "add_arguments raised KeyError"),
        ("nameless", "help must be a non-empty string"),
    ]:
        proc = rwsdk(site, name, "--anything")
        assert proc.returncode == 1, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert lines[0].startswith(f"rwsdk {name}: error: command plugin {name!r} (from rwtest-commands) is broken")
        assert reason in lines[0], lines[0]
    assert rwsdk(site, "hello").stdout == "hello world\n"
    plugins = rwsdk(site, "plugins", "--kind", "command")
    assert plugins.returncode == 0
    status = {line.split()[0]: line.split()[4] for line in plugins.stdout.splitlines()[1:]}
    assert status["crash"] == "broken" and status["hello"] == "loaded" and status["run"] == "loaded"


def test_a_command_plugin_cannot_take_a_core_command(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    site = make_dist(tmp_path, "rwtest-commands", {"rwtest_commands": COMMANDS}, {"check": "rwtest_commands:Check"})
    with pytest.warns(RuntimeWarning, match="command plugin 'check' .* is ignored"):
        code = main(["check"], registry=Registry(paths=[str(site)]))
    assert code == 1  # the core's own ``check`` ran: it asks for plugin names
    assert "one or more plugin NAMEs, or --all" in capfd.readouterr().err


def test_a_missing_first_party_command_names_its_distribution(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    empty = Registry(paths=[str(tmp_path)])  # neither rwsdk-export nor rwsdk-viewer installed
    assert main(["run", "pipeline.toml", "--workers", "2"], registry=empty) == 1
    assert main(["view", "demo.npz"], registry=empty) == 1
    err = capfd.readouterr().err.splitlines()
    assert err == [
        "rwsdk run: error: rwsdk_export is required for this feature: pip install 'rwsdk-export[pipeline]'",
        "rwsdk view: error: rwsdk_viewer is required for this feature: pip install 'rwsdk-viewer[viser]'",
    ]


def test_a_command_claimed_by_two_distributions_says_so(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    make_dist(tmp_path, "rwtest-one", {"rwtest_commands": COMMANDS}, {"hello": "rwtest_commands:Hello"})
    make_dist(tmp_path, "rwtest-two", {}, {"hello": "rwtest_commands:Hello"})
    assert main(["hello"], registry=Registry(paths=[str(tmp_path)])) == 1
    err = capfd.readouterr().err
    assert "command plugin name 'hello' is claimed by several distributions" in err and "rwtest-two" in err
