"""Untrusted robot descriptions (issue 22, security): the trust model of docs/add_your_robot.md.

Each case of the issue, plus a small corpus of our own: code injection through names written into the
generated plugin, file escapes through ``package://`` / symlinks / ``..``, xacro includes / YAML / environment
/ expressions that leave the robot's folders, and a HOT3D object uid that is a path. Each is a typed error
(or, for names, a faithful round trip) and nothing is read or written outside the trust boundary.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from rwsdk.errors import FileFormatError, RwsdkError
from rwsdk.templates import new_embodiment

XACRO_NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'


def robot(name: str = "fuzzbot", mesh: str | None = None, j1: str = "j1", j2: str = "j2", extra: str = "") -> str:
    geom = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>' if mesh else ""
    return f"""<robot name="{name}" {XACRO_NS}>
 <link name="base">{geom}</link>
 <link name="l1"/><link name="l2"/>
 <joint name="{j1}" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
 <joint name="{j2}" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
 {extra}
</robot>
"""


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace("\n", "&#10;")


def _files_under(root: Path) -> set[Path]:
    return {p for p in root.rglob("*")}


@pytest.fixture
def ws(tmp_path: Path) -> Path:
    """tmp/ws/fuzzpkg/{urdf,meshes}: a ROS-style package with one mesh; tmp/outside/: files beyond the boundary."""
    pkg = tmp_path / "ws" / "fuzzpkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "base.stl").write_text("solid s\nendsolid s\n")
    out = tmp_path / "outside"
    out.mkdir()
    (out / "secret.stl").write_text("solid secret\nendsolid secret\n")
    (out / "secret.yaml").write_text("a: 1\n")
    (out / "outside.xacro").write_text(f'<robot {XACRO_NS}><link name="leaked"/></robot>\n')
    return tmp_path


def _refused(urdf: Path, out: Path, match: str | None = None, **kw) -> FileFormatError:
    with pytest.raises(RwsdkError, match=match) as info:
        new_embodiment("fuzzbot", urdf, out, **kw)
    assert not out.exists() or list(out.iterdir()) == []  # nothing written
    return info.value


# --- code injection: names reach the generated files only through serializers ----------------------


def test_urdf_file_name_cannot_inject_code_into_the_generated_module(ws: Path) -> None:
    name = 'x";__import__("pathlib").Path("p").touch();"y.urdf'
    urdf = ws / "ws" / "fuzzpkg" / "urdf" / name
    urdf.write_text(robot())
    dest = new_embodiment("fuzzbot", urdf, ws / "out")
    spec = tomllib.loads((dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "spec.toml").read_text())
    assert spec["model"]["path"] == f"model/{name}"
    assert (dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "model" / name).is_file()
    run = subprocess.run(
        [sys.executable, "-c", "import rwsdk_fuzzbot, sys; print(rwsdk_fuzzbot.__doc__[:40])"],
        cwd=dest, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert not (dest / "p").exists() and not (Path.cwd() / "p").exists()


@pytest.mark.parametrize(
    "title",
    [
        'r"\ndependencies = ["evil-package"]\nx = "',
        "r'''\n[project]\nname = 'evil'",
        'a"""; import os; os.system("touch pwned"); """b',
        "tab\tnl\ncr\rdel\x7fnul-free\u2028end\\",
    ],
)
def test_robot_name_cannot_replace_pyproject_keys(ws: Path, title: str) -> None:
    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "r.urdf"
    urdf.write_text(robot(name=_escape(title)))
    title = ET.fromstring(urdf.read_text()).get("name")  # as the XML parser normalizes it (tab, CR: spaces)
    dest = new_embodiment("fuzzbot", urdf, ws / "out")
    project = tomllib.loads((dest / "pyproject.toml").read_text())["project"]
    assert project["dependencies"] == ["rwsdk[robotics]>=0.1,<0.2"] and project["name"] == "rwsdk-fuzzbot"
    assert project["description"].endswith(title)
    spec = tomllib.loads((dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "spec.toml").read_text())
    assert spec["name"] == title and spec["id"] == "fuzzbot"
    import ast

    mod = ast.parse((dest / "rwsdk_fuzzbot" / "__init__.py").read_text())
    assert title in ast.get_docstring(mod, clean=False)
    assert [type(s).__name__ for s in mod.body] == ["Expr", "ImportFrom", "Assign", "Assign"]


def test_joint_names_round_trip_through_spec_toml(ws: Path) -> None:
    j1, j2 = 'a"b', "c\\d\ne]\n[evil]\nx = 1"
    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "r.urdf"
    urdf.write_text(robot(j1=_escape(j1), j2=_escape(j2)))
    dest = new_embodiment("fuzzbot", urdf, ws / "out")
    spec = tomllib.loads((dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "spec.toml").read_text())
    assert spec["kinematics"]["joints"] == [j1, j2] and "evil" not in spec


def test_hand_and_humanoid_names_go_through_the_serializer() -> None:
    from rwsdk.templates.hand import _q as hand_q
    from rwsdk.templates.humanoid import _q as humanoid_q

    for q in (hand_q, humanoid_q):
        for s in ['x"\n[evil]', "a\\b", "\x00\x1f\x7f"]:
            assert tomllib.loads(f"k = {q(s)}")["k"] == s


# --- file escapes ---------------------------------------------------------------------------------


@pytest.mark.parametrize("uri", ["package://etc/hostname", "package://proc/self/cmdline", "package://proc/self/environ"])
def test_package_uris_do_not_resolve_against_every_ancestor(ws: Path, uri: str) -> None:
    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "r.urdf"
    urdf.write_text(robot(mesh=uri))
    _refused(urdf, ws / "out", "not found")


def test_a_symlinked_package_folder_leading_out_is_refused(ws: Path) -> None:
    share = ws / "ws"
    (share / "evilpkg").symlink_to(ws / "outside")
    (share / "rootpkg").symlink_to("/")
    urdf = share / "fuzzpkg" / "urdf" / "r.urdf"
    for uri in ("package://evilpkg/secret.stl", "package://rootpkg/etc/hostname"):
        urdf.write_text(robot(mesh=uri))
        _refused(urdf, ws / "out", "not found", package_dirs=[share])
        _refused(urdf, ws / "out", "not found")


def test_a_mesh_path_through_a_symlink_with_dotdot_is_refused_and_nothing_is_written_outside(ws: Path) -> None:
    pkg = ws / "ws" / "fuzzpkg"
    deep = pkg / "urdf" / "a" / "b" / "c" / "d" / "e" / "f" / "g" / "h"
    deep.mkdir(parents=True)
    (pkg / "urdf" / "sub").symlink_to(deep)
    (pkg / "urdf" / "x.stl").write_text("solid x\nendsolid x\n")
    urdf = pkg / "urdf" / "r.urdf"
    urdf.write_text(robot(mesh="sub/" + "../" * 8 + "x.stl"))
    before = _files_under(ws)
    _refused(urdf, ws / "out", r"\.\.")
    assert _files_under(ws) - before <= {ws / "out"}
    urdf.write_text(robot(mesh="package://fuzzpkg/urdf/sub/" + "../" * 8 + "x.stl"))
    _refused(urdf, ws / "out", r"\.\.")


def test_a_symlinked_mesh_leading_out_or_to_a_device_is_refused(ws: Path) -> None:
    pkg = ws / "ws" / "fuzzpkg"
    (pkg / "meshes" / "leak.stl").symlink_to(ws / "outside" / "secret.stl")
    (pkg / "meshes" / "zero.stl").symlink_to("/dev/zero")
    os.mkfifo(pkg / "meshes" / "fifo.stl")
    urdf = pkg / "urdf" / "r.urdf"
    for mesh in ("leak", "zero", "fifo"):
        urdf.write_text(robot(mesh=f"package://fuzzpkg/meshes/{mesh}.stl"))
        _refused(urdf, ws / "out", "regular file|not found")


def test_the_ros_layout_and_package_dirs_still_resolve(ws: Path) -> None:
    pkg = ws / "ws" / "fuzzpkg"
    urdf = pkg / "urdf" / "r.urdf"
    urdf.write_text(robot(mesh="package://fuzzpkg/meshes/base.stl"))
    dest = new_embodiment("fuzzbot", urdf, ws / "out")  # the URDF's own package: an ancestor named fuzzpkg
    model = dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "model"
    assert (model / "fuzzpkg" / "meshes" / "base.stl").read_text().startswith("solid s")
    shutil.rmtree(ws / "out")
    (pkg / "meshes" / "inner").symlink_to(pkg / "meshes")  # a symlink that stays inside the package is fine
    urdf.write_text(robot(mesh="package://fuzzpkg/meshes/inner/base.stl"))
    assert new_embodiment("fuzzbot", urdf, ws / "out", package_dirs=[ws / "ws"]).is_dir()


# --- xacro ----------------------------------------------------------------------------------------


def _xacro(ws: Path, body: str, name: str = "r.urdf.xacro") -> Path:
    path = ws / "ws" / "fuzzpkg" / "urdf" / name
    path.write_text(robot(extra=body))
    return path


@pytest.mark.parametrize(
    "include",
    [
        '<xacro:include ns="s" filename="{out}/outside.xacro"/>',
        '<xacro:include\n    filename="{out}/outside.xacro"\n/>',
        "<xacro:include filename='../../../outside/outside.xacro'/>",
        '<xacro:include filename="$(cwd)/../outside/outside.xacro"/>',
        '<xacro:include filename="$(env RWSDK_TEST_OUTSIDE)/outside.xacro"/>',
        '<xacro:include filename="$(optenv RWSDK_TEST_OUTSIDE)/outside.xacro"/>',
        '<xacro:include filename="{out}/*.xacro"/>',
        '<xacro:property name="f" value="{out}/outside.xacro"/><xacro:include filename="${{f}}"/>',
    ],
)
def test_xacro_includes_outside_the_robot_are_refused(ws: Path, include: str, monkeypatch) -> None:
    monkeypatch.setenv("RWSDK_TEST_OUTSIDE", str(ws / "outside"))
    urdf = _xacro(ws, include.format(out=ws / "outside"))
    _refused(urdf, ws / "out", "outside the robot|environment|xacro")


def test_xacro_load_yaml_outside_and_device_files_are_refused(ws: Path) -> None:
    for target in (str(ws / "outside" / "secret.yaml"), "/etc/hostname", "/dev/zero", "/proc/self/environ"):
        urdf = _xacro(ws, f'<xacro:property name="y" value="${{xacro.load_yaml(\'{target}\')}}"/><link name="${{y}}"/>')
        _refused(urdf, ws / "out", "outside the robot")
    (ws / "ws" / "fuzzpkg" / "urdf" / "zero.xacro").symlink_to("/dev/zero")
    _refused(_xacro(ws, '<xacro:include filename="zero.xacro"/>'), ws / "out", "outside the robot")


@pytest.mark.parametrize(
    "expr",
    [
        "${len(python.vars(python.type)['_'+'_subclasses_'+'_'](str.mro()[1]))}",
        "${[(g := (g.gi_frame.f_back.f_back.f_globals['os'].system('touch {mark}') for _ in [1])), list(g)][1]}",
        "${(lambda: 0)}",
        "${'{0.__class__}'.format(1)}",
        "${str.mro()}",
        "$(eval open('{mark}'))",
        "$(eval exec('x=1'))",
    ],
)
def test_xacro_expressions_cannot_run_code(ws: Path, expr: str) -> None:
    mark = ws / "pwned"
    urdf = _xacro(ws, f'<link name="{_escape(expr.replace("{mark}", str(mark)))}"/>')
    _refused(urdf, ws / "out", "refused|xacro")
    assert not mark.exists()


def test_a_plain_xacro_with_an_inside_include_expands(ws: Path) -> None:
    (ws / "ws" / "fuzzpkg" / "urdf" / "parts.xacro").write_text(
        f'<robot {XACRO_NS}><xacro:macro name="tip" params="n"><link name="tip_${{n}}"/><joint name="jt" type="fixed">'
        f'<parent link="l2"/><child link="tip_${{n}}"/></joint></xacro:macro></robot>\n'
    )
    body = (
        '<xacro:include filename="parts.xacro"/><xacro:property name="L" value="0.3"/>'
        '<xacro:tip n="${int(L * 10)}_${max([x * 2 for x in [1, 2]])}_$(eval 1 + 2)"/>'
    )
    dest = new_embodiment("fuzzbot", _xacro(ws, body), ws / "out")
    model = (dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "model" / "r.urdf").read_text()
    assert 'name="tip_3_4_3"' in model


def test_the_core_loader_expands_xacro_under_the_same_confinement(ws: Path) -> None:
    from rwsdk.kinematics.loading import expand_xacro

    urdf = _xacro(ws, f'<xacro:include filename="{ws / "outside" / "outside.xacro"}"/>')
    with pytest.raises(FileFormatError, match="outside the robot"):
        expand_xacro(urdf)
    assert "leaked" in expand_xacro(urdf, (ws / "outside",))  # a folder the caller names is inside the boundary
    import xacro

    assert "vars" in dict.keys(xacro._global_symbols["python"])  # the guard is undone afterwards
    assert "open" not in vars(xacro)


# --- readers --------------------------------------------------------------------------------------


def test_hot3d_object_uid_that_is_a_path_is_refused(tmp_path: Path) -> None:
    pytest.importorskip("rwsdk_readers")
    import rwsdk

    data = Path(__file__).resolve().parent / "data" / "hot3d"
    rec = tmp_path / "P0003_c701bd11"
    shutil.copytree(data / "P0003_c701bd11", rec)
    shutil.copytree(data / "object_library", tmp_path / "object_library")
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "evil.glb").write_bytes(b"glTF")
    csv = rec / "dynamic_objects.csv"
    lines = csv.read_text().splitlines()
    uid = lines[1].split(",")[0]
    csv.write_text("\n".join([lines[0]] + [ln.replace(uid, "../../../x/evil", 1) for ln in lines[1:]]) + "\n")
    with pytest.raises(FileFormatError, match="not a HOT3D uid"):
        rwsdk.load_demo(rec, reader="hot3d")


def test_hand_template_on_a_joint_cycle_is_a_typed_error(ws: Path) -> None:
    """Found by tests/fuzz_corpus.py (seed 1): a joint cycle leaves no leaf link, and fingertip detection indexed
    an empty list (IndexError)."""
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{a}"/><child link="l{b}"/><axis xyz="0 0 1"/>'
        f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i, (a, b) in enumerate([(3, 1), (1, 2), (2, 3)])
    )
    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "cycle.urdf"
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    urdf.write_text(f'<robot name="c">{links}{joints}</robot>')
    with pytest.raises(FileFormatError, match="no leaf link|not connected to the root"):  # the hand tree reads it whole
        new_embodiment("fuzzbot", urdf, ws / "out", kind="hand")


def test_the_core_loader_does_not_resolve_package_uris_outside_the_robot(ws: Path) -> None:
    pytest.importorskip("pinocchio")
    from rwsdk.kinematics import RobotModel

    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "r.urdf"
    uris = ["package://outside/secret.stl"] + (["package://etc/hostname"] if Path("/etc/hostname").is_file() else [])
    for uri in uris:
        urdf.write_text(robot(mesh=uri).replace("<visual>", "<collision>").replace("</visual>", "</collision>"))
        with pytest.raises(FileFormatError, match="outside the robot's packages"):
            RobotModel.from_file(urdf, ee_frame="l2")
    urdf.write_text(robot(mesh="package://fuzzpkg/meshes/base.stl"))
    assert RobotModel.from_file(urdf, ee_frame="l2").nq == 2  # the URDF's own package still resolves


def test_the_generated_distribution_takes_the_umask(ws: Path) -> None:
    import stat

    urdf = ws / "ws" / "fuzzpkg" / "urdf" / "r.urdf"
    urdf.write_text(robot())
    old = os.umask(0o022)
    try:
        dest = new_embodiment("fuzzbot", urdf, ws / "out")
    finally:
        os.umask(old)
    assert stat.S_IMODE(dest.stat().st_mode) == 0o755  # mkdtemp made it 0o700
    assert stat.S_IMODE((dest / "pyproject.toml").stat().st_mode) == 0o644
