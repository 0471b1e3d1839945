"""Fuzzing robot model files: malformed URDF, mesh URIs and xacro includes that escape their package directory.
The robot template (``rwsdk new embodiment``) raises FileFormatError and writes nothing; the core loader is
checked for the same rule."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rwsdk.errors import FileFormatError, RwsdkError
from rwsdk.templates import new_embodiment

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])

ROBOT = """<robot name="fuzzbot">
 <link name="base"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
 <link name="l1"/><link name="l2"/>
 <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
 <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def _tree(root: Path) -> Path:
    """root/share/fuzzpkg/{urdf,meshes}: a package with one mesh, and a secret file outside it."""
    pkg = root / "share" / "fuzzpkg"
    (pkg / "urdf").mkdir(parents=True, exist_ok=True)
    (pkg / "meshes").mkdir(exist_ok=True)
    (pkg / "meshes" / "base.stl").write_text("solid s\nendsolid s\n")
    (root / "share" / "secret.stl").write_text("solid secret\nendsolid secret\n")
    return pkg


def _escaping(pkg: Path) -> st.SearchStrategy[str]:
    ups = st.integers(1, 5).map(lambda n: "../" * n)
    return st.one_of(
        ups.map(lambda u: f"package://fuzzpkg/meshes/{u}secret.stl"),
        ups.map(lambda u: f"package://fuzzpkg/{u}secret.stl"),
        ups.map(lambda u: f"{u}secret.stl"),
        ups.map(lambda u: f"../meshes/{u}secret.stl"),
        st.just(f"file://{pkg.parent / 'secret.stl'}"),
        st.just(str(pkg.parent / "secret.stl")),
        st.just("package://../secret.stl"),
        st.just("package:///secret.stl"),
    )


@SETTINGS
@given(data=st.data())
def test_template_refuses_escaping_mesh_paths(tmp_path_factory, data):
    root = tmp_path_factory.mktemp("esc")
    pkg = _tree(root)
    mesh = data.draw(_escaping(pkg))
    urdf = pkg / "urdf" / "fuzzbot.urdf"
    urdf.write_text(ROBOT.format(mesh=mesh))
    out = root / "out"
    with pytest.raises(FileFormatError):
        new_embodiment("fuzzbot", urdf, out, package_dirs=[root / "share"])
    assert not out.exists() or list(out.iterdir()) == []  # no partial distribution


def test_template_accepts_the_same_robot_with_an_inside_mesh(tmp_path):
    pkg = _tree(tmp_path)
    urdf = pkg / "urdf" / "fuzzbot.urdf"
    urdf.write_text(ROBOT.format(mesh="package://fuzzpkg/meshes/base.stl"))
    dest = new_embodiment("fuzzbot", urdf, tmp_path / "out", package_dirs=[tmp_path / "share"])
    assert (dest / "rwsdk_fuzzbot" / "robots" / "fuzzbot" / "model" / "fuzzpkg" / "meshes" / "base.stl").is_file()
    assert not list((dest / "rwsdk_fuzzbot").rglob("secret.stl"))


@SETTINGS
@given(ups=st.integers(1, 4), nested=st.booleans())
def test_template_refuses_escaping_xacro_includes(tmp_path_factory, ups, nested):
    root = tmp_path_factory.mktemp("xacro")
    pkg = _tree(root)
    (root / "share" / "outside.xacro").write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"/>\n')
    target = "../" * ups + "outside.xacro"
    inc = f'<xacro:include filename="{target}"/>'
    main = pkg / "urdf" / "fuzzbot.urdf.xacro"
    if nested:
        (pkg / "urdf" / "inner.xacro").write_text(f'<robot xmlns:xacro="http://www.ros.org/wiki/xacro">{inc}</robot>\n')
        inc = '<xacro:include filename="inner.xacro"/>'
    main.write_text(
        ROBOT.format(mesh="package://fuzzpkg/meshes/base.stl")
        .replace("<robot ", '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" ')
        .replace("</robot>", inc + "\n</robot>")
    )
    with pytest.raises(FileFormatError):
        new_embodiment("fuzzbot", main, root / "out", package_dirs=[pkg])
    assert not (root / "out").exists() or list((root / "out").iterdir()) == []


@SETTINGS
@given(
    text=st.one_of(
        st.text(max_size=200),
        st.binary(max_size=200).map(lambda b: b.decode("latin-1")),
        st.sampled_from(
            [
                "<robot/>",
                "<robot name='x'><link name='a'/></robot>",
                "<urdf/>",
                "<robot><joint name='j' type='revolute'/></robot>",
                ROBOT.replace('lower="-1"', 'lower="abc"'),
                ROBOT.replace('<parent link="base"/>', '<parent link="l2"/>'),
                ROBOT[: len(ROBOT) // 2],
            ]
        ),
    )
)
def test_template_malformed_urdf_is_a_typed_error(tmp_path_factory, text):
    root = tmp_path_factory.mktemp("bad")
    urdf = root / "bad.urdf"
    urdf.write_text(text, encoding="utf-8", errors="surrogatepass")
    with pytest.raises(RwsdkError):
        new_embodiment("fuzzbot", urdf, root / "out")
    assert not (root / "out").exists()


def test_core_loader_refuses_escaping_mesh_paths(tmp_path):
    from rwsdk.kinematics import RobotModel

    pkg = _tree(tmp_path)
    urdf = pkg / "urdf" / "fuzzbot.urdf"
    urdf.write_text(ROBOT.format(mesh="package://fuzzpkg/../secret.stl"))
    with pytest.raises(FileFormatError):
        RobotModel.from_file(urdf, ee_frame="l2", package_dirs=[str(tmp_path / "share")])
