"""URDF import/export (exo.urdf) and pinocchio as an independent reference for the dynamics.

pinocchio is a test dependency (``pip install -e .[test]``): these tests fail, not skip, without it.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import warnings

import exo
import numpy as np
import pinocchio as pin
import pytest
from exo.urdf import matrix_to_rpy, parse_urdf, rpy_to_matrix, to_urdf

N = 4
RNG_STATES = 20


# ----------------------------------------------------------------------------------------------
# Helpers


def random_params(seed: int) -> dict[str, np.ndarray]:
    """A general 4-joint chain: tilted frames, oblique axes, full inertias, non-vertical gravity."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(N, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    mass = rng.uniform(0.3, 3.0, N)
    inertia = np.empty((N, 3, 3))
    for i in range(N):
        # A solid box of random sides, rotated: always physical (triangle inequality holds).
        a, b, c = rng.uniform(0.02, 0.3, 3)
        box = mass[i] / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        rot = rpy_to_matrix(rng.uniform(-np.pi, np.pi, 3))
        inertia[i] = rot @ box @ rot.T
        inertia[i] = 0.5 * (inertia[i] + inertia[i].T)
    lower = rng.uniform(-2.5, -0.5, N)
    gravity = rng.normal(size=3)
    return {
        "origin_xyz": rng.uniform(-0.3, 0.3, (N, 3)),
        "origin_rpy": rng.uniform(-np.pi, np.pi, (N, 3)),
        "axis": axis,
        "mass": mass,
        "com": rng.uniform(-0.2, 0.2, (N, 3)),
        "inertia": inertia,
        "lower": lower,
        "upper": lower + rng.uniform(0.5, 4.0, N),
        "velocity": rng.uniform(1.0, 5.0, N),
        "effort": rng.uniform(5.0, 80.0, N),
        "viscous": rng.uniform(0.0, 0.5, N),
        "coulomb": rng.uniform(0.0, 0.5, N),
        "coulomb_velocity": rng.uniform(0.01, 0.2, N),
        "gravity": 9.81 * gravity / np.linalg.norm(gravity),
    }


MODELS = {
    "default": lambda: exo.ArmModel(),
    "subject_1.80m_82kg": lambda: exo.ArmModel(height=1.80, mass=82.0),
    "random_1": lambda: exo.ArmModel.from_params(["a", "b", "c", "d"], random_params(1)),
    "random_2": lambda: exo.ArmModel.from_params(["j1", "j2", "j3", "j4"], random_params(2)),
}


@pytest.fixture(params=sorted(MODELS))
def arm(request) -> exo.ArmModel:
    return MODELS[request.param]()


def states(seed: int, count: int = RNG_STATES):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (
            rng.uniform(-np.pi, np.pi, N),
            rng.normal(0.0, 2.0, N),
            rng.normal(0.0, 5.0, N),
            rng.normal(0.0, 10.0, N),
        )


def frictionless(arm: exo.ArmModel) -> exo.ArmModel:
    p = arm.params()
    p["viscous"] = np.zeros(N)
    p["coulomb"] = np.zeros(N)
    return exo.ArmModel.from_params(arm.joint_names, p)


def assert_same_dynamics(a: exo.ArmModel, b: exo.ArmModel, tol: float = 1e-12) -> None:
    """M, G, C, C(q, qd), ID and FD of a and b agree on random states (absolute, SI units)."""
    for q, qd, qdd, tau in states(11):
        for name, x, y in (
            ("M", a.mass_matrix(q), b.mass_matrix(q)),
            ("G", a.gravity(q), b.gravity(q)),
            ("C", a.coriolis(q, qd), b.coriolis(q, qd)),
            ("Cmat", a.coriolis_matrix(q, qd), b.coriolis_matrix(q, qd)),
            ("ID", a.inverse_dynamics(q, qd, qdd), b.inverse_dynamics(q, qd, qdd)),
            ("FD", a.forward_dynamics(q, qd, tau), b.forward_dynamics(q, qd, tau)),
            ("poses", a.link_poses(q), b.link_poses(q)),
        ):
            scale = max(1.0, float(np.max(np.abs(y))))
            np.testing.assert_allclose(x, y, rtol=0, atol=tol * scale, err_msg=name)


def rel_err(x, y) -> float:
    """max |x − y| / max |y| (norm-wise relative error)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.max(np.abs(x - y)) / max(float(np.max(np.abs(y))), 1e-300))


# ----------------------------------------------------------------------------------------------
# Export -> import


def test_round_trip_params_exact(arm):
    names, params = parse_urdf(arm.to_urdf())
    assert names == arm.joint_names
    expected = arm.params()
    assert list(params) == list(expected)
    for key, value in expected.items():
        assert params[key].shape == value.shape, key
        np.testing.assert_allclose(params[key], value, rtol=0, atol=1e-15, err_msg=key)


def test_round_trip_dynamics(arm):
    back = exo.ArmModel.from_urdf(arm.to_urdf(name="round_trip"))
    assert back.joint_names == arm.joint_names
    assert_same_dynamics(back, arm, tol=1e-12)


def test_export_structure():
    arm = exo.ArmModel()
    xml = arm.to_urdf(name="my_arm")
    assert xml.startswith("<?xml")
    assert 'name="my_arm"' in xml
    for joint in arm.joint_names:
        assert f'<joint name="{joint}" type="revolute">' in xml
        assert f'<link name="{joint}_link">' in xml
    assert '<link name="base_link"' in xml
    assert 'xmlns:exo="' + exo.urdf.EXO_NAMESPACE + '"' in xml
    assert "<exo:gravity" in xml and "coulomb_velocity=" in xml
    # The module function and the method agree.
    assert to_urdf(arm.joint_names, arm.params(), name="my_arm") == xml


def test_export_loads_in_pinocchio_with_its_limits_and_friction():
    arm = exo.ArmModel()
    p = arm.params()
    model = pin.buildModelFromXML(arm.to_urdf())
    assert list(model.names)[1:] == arm.joint_names
    np.testing.assert_array_equal(model.lowerPositionLimit, p["lower"])
    np.testing.assert_array_equal(model.upperPositionLimit, p["upper"])
    np.testing.assert_array_equal(model.velocityLimit, p["velocity"])
    np.testing.assert_array_equal(model.effortLimit, p["effort"])
    np.testing.assert_array_equal(model.damping, p["viscous"])
    np.testing.assert_array_equal(model.friction, p["coulomb"])


def test_import_from_path(tmp_path):
    arm = MODELS["random_1"]()
    path = tmp_path / "arm.urdf"
    path.write_text(arm.to_urdf())
    for source in (path, str(path), os.fspath(path)):
        assert_same_dynamics(exo.ArmModel.from_urdf(source), arm)
    # Leading whitespace before the XML, and bytes.
    assert_same_dynamics(exo.ArmModel.from_urdf("\n   " + arm.to_urdf()), arm)
    assert_same_dynamics(exo.ArmModel.from_urdf(arm.to_urdf().encode()), arm)


def test_rpy_helpers_round_trip():
    rng = np.random.default_rng(3)
    angles = list(rng.uniform(-np.pi, np.pi, (50, 3)))
    angles += [np.array([0.3, np.pi / 2, -0.2]), np.array([1.0, -np.pi / 2, 0.5]), np.zeros(3)]
    angles += [np.array([0.3, np.pi / 2 - 1e-9, -0.2])]
    for rpy in angles:
        rot = rpy_to_matrix(rpy)
        np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(rot)), rot, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rot, pin.rpy.rpyToMatrix(*rpy), rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------------------------
# Defaults of a minimal URDF


LIMIT = '<limit lower="-1" upper="1" velocity="2" effort="20"/>'


def link(name: str, mass: float | None = 1.0, com: str = "0 0 -0.1", rpy: str = "0 0 0") -> str:
    if mass is None:
        return f'<link name="{name}"/>'
    return (
        f'<link name="{name}"><inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>'
    )


def joint(
    name: str,
    parent: str,
    child: str,
    *,
    type: str = "revolute",  # noqa: A002 - the URDF attribute
    body: str | None = None,
) -> str:
    if body is None:
        body = '<origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/>' + LIMIT
    return (
        f'<joint name="{name}" type="{type}"><parent link="{parent}"/><child link="{child}"/>{body}</joint>'
    )


def chain(*parts: str) -> str:
    return '<?xml version="1.0"?>\n<robot name="t">\n' + "\n".join(parts) + "\n</robot>\n"


def four_joints(**overrides: str) -> str:
    """base -> j1 -> l1 -> j2 -> l2 -> j3 -> l3 -> j4 -> l4, with overridden joint bodies."""
    parts = [link("base", None)]
    for i in range(1, 5):
        parts.append(joint(f"j{i}", "base" if i == 1 else f"l{i - 1}", f"l{i}", body=overrides.get(f"j{i}")))
        parts.append(link(f"l{i}"))
    return chain(*parts)


def test_minimal_urdf_defaults():
    names, p = parse_urdf(four_joints(j1=LIMIT))
    assert names == ["j1", "j2", "j3", "j4"]
    np.testing.assert_array_equal(p["origin_xyz"][0], 0.0)  # no <origin>: identity
    np.testing.assert_array_equal(p["origin_rpy"][0], 0.0)
    np.testing.assert_array_equal(p["axis"][0], [1.0, 0.0, 0.0])  # no <axis>: URDF default
    np.testing.assert_array_equal(p["axis"][1], [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(p["viscous"], 0.0)  # no <dynamics>
    np.testing.assert_array_equal(p["coulomb"], 0.0)
    np.testing.assert_array_equal(p["coulomb_velocity"], 0.05)  # exo default
    np.testing.assert_array_equal(p["gravity"], [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(p["mass"], 1.0)
    np.testing.assert_array_equal(p["com"][0], [0.0, 0.0, -0.1])
    np.testing.assert_array_equal(p["inertia"][0], np.diag([0.01, 0.02, 0.015]))
    exo.ArmModel.from_params(names, p)  # a valid model


def test_axis_is_normalised_and_inertial_rotation_applied():
    rpy = (0.4, -0.7, 1.1)
    xml = four_joints(j2='<axis xyz="0 3 4"/><limit lower="-1" upper="1" velocity="2" effort="20"/>').replace(
        '<link name="l3"><inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/>',
        f'<link name="l3"><inertial><origin xyz="0 0 -0.1" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>',
    )
    _, p = parse_urdf(xml)
    np.testing.assert_allclose(p["axis"][1], [0.0, 0.6, 0.8], rtol=0, atol=1e-16)
    rot = pin.rpy.rpyToMatrix(*rpy)
    np.testing.assert_allclose(
        p["inertia"][2], rot @ np.diag([0.01, 0.02, 0.015]) @ rot.T, rtol=0, atol=1e-16
    )


# ----------------------------------------------------------------------------------------------
# Fixed joints


def merged(a, b):
    """(mass, com, inertia about com) of two bodies in one frame: the parallel-axis theorem."""
    m = a[0] + b[0]
    c = (a[0] * a[1] + b[0] * b[1]) / m
    total = np.zeros((3, 3))
    for mi, ci, ii in (a, b):
        d = ci - c
        total += ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, total


def num(x) -> str:
    return repr(float(x))


def xyz_rpy(v) -> str:
    return " ".join(num(x) for x in v)


def inertial_xml(mass: float, com, inertia, rpy=(0.0, 0.0, 0.0)) -> str:
    """An <inertial> whose frame is rotated by rpy: the inertia is written in that rotated frame."""
    rot = pin.rpy.rpyToMatrix(*rpy)
    i = rot.T @ np.asarray(inertia) @ rot
    return (
        f'<inertial><origin xyz="{xyz_rpy(com)}" rpy="{xyz_rpy(rpy)}"/><mass value="{num(mass)}"/>'
        f'<inertia ixx="{num(i[0, 0])}" ixy="{num(i[0, 1])}" ixz="{num(i[0, 2])}" iyy="{num(i[1, 1])}" '
        f'iyz="{num(i[1, 2])}" izz="{num(i[2, 2])}"/></inertial>'
    )


def fixed_joint_case():
    """A 4-joint URDF with fixed joints, and the merged chain it must import to, built by hand.

    base -F0-> mount (2 kg, part of the base) -a-> A -b-> B -Fmid-> B_ext (0.7 kg)
    -c-> C -d-> D -Ftool-> tool (0.4 kg)
    """
    p = random_params(7)
    names = ["a", "b", "c", "d"]
    rng = np.random.default_rng(8)

    def transform(xyz, rpy):
        t = np.eye(4)
        t[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
        t[:3, 3] = xyz
        return t

    def split(t):
        return t[:3, 3], pin.rpy.matrixToRpy(t[:3, :3])

    t0 = transform(rng.uniform(-0.2, 0.2, 3), rng.uniform(-1, 1, 3))  # base -> mount
    tmid = transform(rng.uniform(-0.2, 0.2, 3), rng.uniform(-1, 1, 3))  # B -> B_ext
    ttool = transform(rng.uniform(-0.2, 0.2, 3), rng.uniform(-1, 1, 3))  # D -> tool
    t_a = transform(p["origin_xyz"][0], p["origin_rpy"][0])
    t_c = transform(p["origin_xyz"][2], p["origin_rpy"][2])
    a_in_mount = split(np.linalg.inv(t0) @ t_a)  # so that mount ∘ a = the chain's joint a
    c_in_ext = split(np.linalg.inv(tmid) @ t_c)

    ext = (0.7, np.array([0.05, -0.02, 0.1]), np.diag([0.003, 0.002, 0.004]))
    tool = (0.4, np.array([0.0, 0.03, -0.05]), np.array([[2e-3, 1e-4, 0], [1e-4, 1e-3, 0], [0, 0, 1.5e-3]]))

    def body(i):
        return p["mass"][i], p["com"][i], p["inertia"][i]

    def rev(i, parent, child, origin):
        xyz, rpy = origin
        return (
            f'<joint name="{names[i]}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz_rpy(xyz)}" rpy="{xyz_rpy(rpy)}"/><axis xyz="{xyz_rpy(p["axis"][i])}"/>'
            f'<limit lower="{num(p["lower"][i])}" upper="{num(p["upper"][i])}" '
            f'velocity="{num(p["velocity"][i])}" effort="{num(p["effort"][i])}"/>'
            f'<dynamics damping="{num(p["viscous"][i])}" friction="{num(p["coulomb"][i])}"/></joint>'
        )

    def fixed(name, parent, child, t):
        xyz, rpy = split(t)
        return (
            f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz_rpy(xyz)}" rpy="{xyz_rpy(rpy)}"/></joint>'
        )

    def lnk(name, b=None, rpy=(0.0, 0.0, 0.0)):
        return f'<link name="{name}">{"" if b is None else inertial_xml(*b, rpy=rpy)}</link>'

    xml = chain(
        lnk("base", (5.0, np.zeros(3), np.eye(3))),
        fixed("F0", "base", "mount", t0),
        lnk("mount", (2.0, np.array([0.1, 0, 0]), np.eye(3) * 0.01)),
        rev(0, "mount", "A", a_in_mount),
        lnk("A", body(0), rpy=(0.3, 0.2, 0.1)),
        rev(1, "A", "B", (p["origin_xyz"][1], p["origin_rpy"][1])),
        lnk("B", body(1)),
        fixed("Fmid", "B", "B_ext", tmid),
        lnk("B_ext", ext, rpy=(-0.5, 0.4, 1.2)),
        rev(2, "B_ext", "C", c_in_ext),
        lnk("C", body(2)),
        rev(3, "C", "D", (p["origin_xyz"][3], p["origin_rpy"][3])),
        lnk("D", body(3)),
        fixed("Ftool", "D", "tool", ttool),
        lnk("tool", tool),
        '<transmission name="t1"><type>SimpleTransmission</type></transmission>',
        '<gazebo reference="tool"><material>Gazebo/Red</material></gazebo>',
    )
    # Expected merged chain (by hand): the extension and the tool move with B and D; the mount's
    # mass is the base's; joint origins are the chain's own.
    expected = {k: np.array(v, copy=True) for k, v in p.items()}
    expected["gravity"] = np.array([0.0, 0.0, -9.81])
    expected["coulomb_velocity"] = np.full(N, 0.05)
    for i, (t, extra) in ((1, (tmid, ext)), (3, (ttool, tool))):
        rot, pos = t[:3, :3], t[:3, 3]
        moved = (extra[0], rot @ extra[1] + pos, rot @ extra[2] @ rot.T)
        m, c, inertia = merged(body(i), moved)
        expected["mass"][i], expected["com"][i], expected["inertia"][i] = m, c, inertia
    return xml, names, expected


def test_fixed_joints_merge_to_the_hand_built_chain():
    xml, names, expected = fixed_joint_case()
    got_names, got = parse_urdf(xml)
    assert got_names == names
    for key in ("origin_xyz", "axis", "mass", "com", "inertia", "lower", "upper", "viscous", "coulomb"):
        np.testing.assert_allclose(got[key], expected[key], rtol=0, atol=1e-12, err_msg=key)
    for i in range(N):  # rpy of a composed rotation need not be the same triple: compare rotations
        np.testing.assert_allclose(
            rpy_to_matrix(got["origin_rpy"][i]), rpy_to_matrix(expected["origin_rpy"][i]), atol=1e-12
        )
    assert_same_dynamics(exo.ArmModel.from_urdf(xml), exo.ArmModel.from_params(names, expected))


def test_fixed_joints_agree_with_pinocchio():
    """pinocchio merges fixed joints itself: its dynamics of the same file must match exo's."""
    xml, _, _ = fixed_joint_case()
    arm = frictionless(exo.ArmModel.from_urdf(xml))
    model = pin.buildModelFromXML(xml)
    model.gravity.linear = arm.params()["gravity"]
    data = model.createData()
    for q, qd, qdd, _ in states(12):
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        assert rel_err(arm.mass_matrix(q), m) < 1e-9
        assert rel_err(arm.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd)) < 1e-9


# ----------------------------------------------------------------------------------------------
# Errors: exo.UrdfError naming the element (and the file)


@contextlib.contextmanager
def urdf_error(*parts: str):
    with pytest.raises(exo.UrdfError) as info:
        yield info
    err = info.value
    assert isinstance(err, exo.ModelError) and isinstance(err, exo.ExoError) and isinstance(err, ValueError)
    for part in parts:
        assert part in str(err), (part, str(err))


@pytest.mark.parametrize(
    ("xml", "parts"),
    [
        pytest.param(
            '<robot name="t">\n<link name="a">\n</robot>',
            ("URDF string", "unparsable XML", "line 3"),
            id="xml",
        ),
        pytest.param("<robot name='t'", ("unparsable XML", "line 1"), id="truncated"),
        pytest.param('<model name="t"/>', ("<model", "<robot>"), id="root-element"),
        pytest.param(
            chain(
                link("base", None),
                joint("j1", "base", "l1"),
                link("l1"),
                joint("j2", "base", "l2"),
                link("l2"),
            ),
            ('<link name="base">', "'j1'", "'j2'", "branches"),
            id="branch",
        ),
        *[
            pytest.param(
                four_joints().replace('name="j2" type="revolute"', f'name="j2" type="{kind}"'),
                ('<joint name="j2">', f"'{kind}'"),
                id=kind,
            )
            for kind in ("prismatic", "floating", "planar", "hinge")
        ],
        pytest.param(four_joints(j2='<axis xyz="0 1 0"/>'), ('<joint name="j2">', "<limit"), id="no-limit"),
        pytest.param(
            four_joints(j2='<axis xyz="0 0 0"/>' + LIMIT),
            ('<joint name="j2"> <axis>', "non-zero"),
            id="zero-axis",
        ),
        pytest.param(
            four_joints(j2="<axis/>" + LIMIT),
            ('<joint name="j2"> <axis>', "missing attribute 'xyz'"),
            id="axis-xyz",
        ),
        pytest.param(
            four_joints(j2='<axis xyz="0 1 x"/>' + LIMIT),
            ('<joint name="j2"> <axis>', "'xyz'", "'0 1 x'"),
            id="axis-non-numeric",
        ),
        pytest.param(
            four_joints(j3='<origin xyz="0 0"/>' + LIMIT),
            ('<joint name="j3"> <origin>', "'xyz'", "3 finite numbers"),
            id="origin-two-numbers",
        ),
        pytest.param(
            four_joints(j3='<origin rpy="0 nan 0"/>' + LIMIT),
            ('<joint name="j3"> <origin>', "'rpy'", "finite"),
            id="origin-nan",
        ),
        pytest.param(
            four_joints().replace('<mass value="1.0"/>', '<mass value="heavy"/>', 1),
            ('<link name="l1"> <mass>', "'value'", "'heavy'"),
            id="mass-non-numeric",
        ),
        pytest.param(
            four_joints().replace('<mass value="1.0"/>', '<mass value="-1"/>', 1),
            ('<link name="l1"> <mass>', ">= 0"),
            id="mass-negative",
        ),
        pytest.param(
            four_joints().replace('ixx="0.01"', 'ixx="inf"', 1),
            ('<link name="l1"> <inertia>', "'ixx'", "finite"),
            id="inertia-inf",
        ),
        pytest.param(
            four_joints().replace(' iyy="0.02"', "", 1),
            ('<link name="l1"> <inertia>', "missing attribute 'iyy'"),
            id="inertia-missing",
        ),
        pytest.param(
            four_joints().replace('<mass value="1.0"/>', "", 1),
            ('<link name="l1"> <inertial>', "<mass>"),
            id="no-mass",
        ),
        pytest.param(
            four_joints(j1='<limit lower="-1" upper="1" velocity="2" effort="lots"/>'),
            ('<joint name="j1"> <limit>', "'effort'", "'lots'"),
            id="limit-non-numeric",
        ),
        pytest.param(
            four_joints(j1='<limit lower="-1" upper="1" effort="3"/>'),
            ('<joint name="j1"> <limit>', "missing attribute 'velocity'"),
            id="limit-no-velocity",
        ),
        pytest.param(
            four_joints(j1='<limit lower="1" upper="1" velocity="2" effort="3"/>'),
            ('<joint name="j1"> <limit>', "lower", "upper"),
            id="limit-empty-range",
        ),
        pytest.param(
            four_joints(j1='<limit velocity="2" effort="3"/>'),
            ('<joint name="j1"> <limit>', "lower (0.0) must be < upper (0.0)"),
            id="limit-default-range",
        ),
        pytest.param(
            four_joints(j1='<limit lower="-1" upper="1" velocity="0" effort="3"/>'),
            ('<joint name="j1"> <limit>', "velocity must be > 0"),
            id="limit-velocity-zero",
        ),
        pytest.param(
            four_joints(j1='<limit lower="-1" upper="1" velocity="1" effort="-3"/>'),
            ('<joint name="j1"> <limit>', "effort must be > 0"),
            id="limit-effort-negative",
        ),
        pytest.param(
            four_joints(j4=LIMIT + '<dynamics damping="-0.1"/>'),
            ('<joint name="j4"> <dynamics>', ">= 0"),
            id="damping-negative",
        ),
        pytest.param(
            four_joints(j4=LIMIT + '<dynamics damping="0.1" friction="abc"/>'),
            ('<joint name="j4"> <dynamics>', "'friction'", "'abc'"),
            id="friction-non-numeric",
        ),
        pytest.param(
            four_joints(j4=LIMIT + '<mimic joint="j3"/>'), ('<joint name="j4"> <mimic>', "mimic"), id="mimic"
        ),
        pytest.param(
            four_joints().replace('<child link="l4"/>', '<child link="nowhere"/>'),
            ('<joint name="j4"> <child>', "'nowhere'", "not defined"),
            id="undefined-link",
        ),
        pytest.param(
            four_joints().replace('<child link="l4"/>', "", 1),
            ('<joint name="j4">', "missing <child>"),
            id="no-child",
        ),
        pytest.param(
            four_joints().replace("</robot>", joint("again", "l1", "l4") + "</robot>"),
            ('<joint name="again">', "'l4'", "already the child"),
            id="two-parents",
        ),
        pytest.param(
            four_joints().replace("</robot>", link("stray") + "</robot>"),
            ("<robot", "'base'", "'stray'", "roots"),
            id="two-roots",
        ),
        pytest.param(
            four_joints().replace("</robot>", link("l2") + "</robot>"),
            ('<link name="l2">', "duplicate link"),
            id="duplicate-link",
        ),
        pytest.param(
            four_joints().replace('name="j4"', 'name="j3"'),
            ('<joint name="j3">', "duplicate joint"),
            id="dup-joint",
        ),
    ],
)
def test_errors_name_the_element(xml, parts):
    with urdf_error(*parts):
        parse_urdf(xml)
    with urdf_error(*parts):
        exo.ArmModel.from_urdf(xml)


def test_error_names_the_file_and_line(tmp_path):
    path = tmp_path / "bad_arm.urdf"
    path.write_text(four_joints(j2='<axis xyz="0 0 0"/>' + LIMIT))
    with urdf_error(str(path), '<joint name="j2"> <axis>', "(line "):
        exo.ArmModel.from_urdf(path)
    path.write_text("<robot>\n  <link name='a'>\n</robot>\n")
    with urdf_error(str(path), "unparsable XML", "line 3"):
        parse_urdf(str(path))


def test_bad_sources():
    with urdf_error("no such URDF file", "missing.urdf"):
        parse_urdf("missing.urdf")
    with urdf_error("no such URDF file"):
        parse_urdf(pathlib.Path("/nonexistent/dir/arm.urdf"))
    with urdf_error("path_or_xml", "int"):
        parse_urdf(42)  # type: ignore[arg-type]


def test_a_byte_order_mark_and_text_that_is_no_path(tmp_path):
    """A URDF saved with a byte-order mark reads the same as a path, as bytes and as the text
    ``open().read()`` gives (which keeps U+FEFF); text that is neither a path nor XML is refused
    quoting its start, not the whole text as a file name."""
    xml = four_joints()
    path = tmp_path / "bom.urdf"
    path.write_text(xml, encoding="utf-8-sig")
    expected = parse_urdf(xml)
    for source in (path, path.read_text(encoding="utf-8"), path.read_bytes()):
        names, params = parse_urdf(source)
        assert names == expected[0]
        for key, value in expected[1].items():
            np.testing.assert_array_equal(params[key], value)
    with urdf_error("path_or_xml: expected a URDF file path or an XML string starting with '<'", "…"):
        parse_urdf("# my arm\n" + xml)


def test_a_joint_that_moves_no_mass_is_named_when_the_arm_is_loaded():
    """A massless tip link (``<mass value="0"/>`` and zero inertia on the last revolute joint's
    link) leaves M(q) singular everywhere: refused at import, naming that joint, instead of every
    simulation failing with "the mass matrix is not positive definite". Inside the chain, with
    mass after it, a massless link is fine."""
    zero = '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    massless = '<inertial><mass value="0"/>' + zero + "</inertial>"
    tip = four_joints().replace(
        '<link name="l4"><inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="1.0"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>',
        f'<link name="l4">{massless}</link>',
    )
    assert tip != four_joints()
    with pytest.raises(exo.ModelError, match=r'joint "j4".*moved inertia.*mass matrix is singular'):
        exo.ArmModel.from_urdf(tip)
    middle = four_joints().replace(
        '<link name="l2"><inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="1.0"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>',
        f'<link name="l2">{massless}</link>',
    )
    assert middle != four_joints()
    arm = exo.ArmModel.from_urdf(middle)
    assert np.all(np.linalg.eigvalsh(arm.mass_matrix(np.full(4, 0.3))) > 0)


def test_continuous_joint_without_limits_turns_one_turn_with_a_warning():
    xml = four_joints().replace('name="j1" type="revolute"', 'name="j1" type="continuous"')
    with pytest.warns(
        exo.ModelWarning, match=r'URDF string: <joint name="j1"> \(line \d+\): continuous'
    ) as info:
        names, params = parse_urdf(xml)
    assert "[-π, π]" in str(info[0].message) and "--limits j1=LOWER:UPPER" in str(info[0].message)
    assert (params["lower"][0], params["upper"][0]) == (-np.pi, np.pi)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert parse_urdf(xml, limits={"j1": (-1.0, 2.0)})[1]["upper"][0] == 2.0


def test_wrong_joint_count_is_model_error():
    xml = chain(
        link("base", None), joint("j1", "base", "l1"), link("l1"), joint("j2", "l1", "l2"), link("l2")
    )
    names, params = parse_urdf(xml)  # the parser takes any count ...
    assert names == ["j1", "j2"] and params["mass"].shape == (2,)
    arm = exo.ArmModel.from_urdf(xml)  # ... and so does the model (exo.SUPPORTED_JOINT_COUNTS)
    assert arm.joint_names == ["j1", "j2"] and arm.n_joints == 2


def test_to_urdf_rejects_bad_params():
    arm = exo.ArmModel()
    with urdf_error("unique"):
        to_urdf(["a", "a", "b", "c"], arm.params())
    p = arm.params()
    del p["mass"]
    with urdf_error("'mass'"):
        to_urdf(arm.joint_names, p)
    p = arm.params()
    p["com"] = p["com"][:3]
    with urdf_error("'com'", "(4, 3)", "(3, 3)"):
        to_urdf(arm.joint_names, p)


# ----------------------------------------------------------------------------------------------
# Independent reference: pinocchio loading the exported URDF

REL_TOL = 1e-9


def pinocchio_errors(arm: exo.ArmModel) -> dict[str, float]:
    """Max relative error of every quantity against pinocchio over RNG_STATES random states."""
    model = pin.buildModelFromXML(arm.to_urdf())
    model.gravity.linear = arm.params()["gravity"]
    data = model.createData()
    still = pin.Model(model)  # without gravity: RNEA at qdd = 0 is the Coriolis vector alone
    still.gravity.linear = np.zeros(3)
    still_data = still.createData()
    ideal = frictionless(arm)
    errs: dict[str, float] = {}

    def record(name, x, y):
        errs[name] = max(errs.get(name, 0.0), rel_err(x, y))

    for q, qd, qdd, tau in states(21):
        m = pin.crba(model, data, q)
        record("mass_matrix", arm.mass_matrix(q), np.triu(m) + np.triu(m, 1).T)
        record("gravity", arm.gravity(q), pin.computeGeneralizedGravity(model, data, q))
        record(
            "inverse_dynamics",
            arm.inverse_dynamics(q, qd, qdd) - arm.friction(qd),
            pin.rnea(model, data, q, qd, qdd),
        )
        record("coriolis", arm.coriolis(q, qd), pin.rnea(still, still_data, q, qd, np.zeros(N)))
        record("forward_dynamics", ideal.forward_dynamics(q, qd, tau), pin.aba(model, data, q, qd, tau))
        c = pin.computeCoriolisMatrix(model, data, q, qd).copy()
        record("coriolis_matrix@qd", arm.coriolis_matrix(q, qd) @ qd, c @ qd)
        record("coriolis_matrix", arm.coriolis_matrix(q, qd), c)
        record("kinetic_energy", arm.kinetic_energy(q, qd), pin.computeKineticEnergy(model, data, q, qd))
    return errs


def test_pinocchio_reference(arm):
    errs = pinocchio_errors(arm)
    print("\nmax relative error vs pinocchio:", {k: f"{v:.1e}" for k, v in errs.items()})
    for name, err in errs.items():
        # pinocchio's C need not be exo's Christoffel C (both satisfy Ṁ − 2C skew and give C·qd),
        # but on these chains (oblique axes, full inertias) they agree entry by entry: compared too.
        assert err < REL_TOL, (name, err)


def test_pinocchio_frames_match_link_poses():
    arm = MODELS["random_1"]()
    model = pin.buildModelFromXML(arm.to_urdf())
    data = model.createData()
    for q, _, _, _ in states(31, 5):
        pin.forwardKinematics(model, data, q)
        poses = arm.link_poses(q)
        for i in range(N):
            np.testing.assert_allclose(poses[i], data.oMi[i + 1].homogeneous, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# Description files written for exo (tests/data/urdf): trees, locked joints, limits, xacro

DATA = pathlib.Path(__file__).parent / "data" / "urdf"


def pruned(path: pathlib.Path, keep_links: set[str]) -> str:
    """The URDF with only ``keep_links`` and the joints between them (a reference for pinocchio)."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    for el in list(root):
        if el.tag == "link" and el.get("name") not in keep_links:
            root.remove(el)
        elif el.tag == "joint":
            ends = {el.find("parent").get("link"), el.find("child").get("link")}  # type: ignore[union-attr]
            if not ends <= keep_links:
                root.remove(el)
        elif el.tag in ("transmission", "gazebo"):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def locked_model(path: pathlib.Path, positions: dict[str, float]) -> pin.Model:
    """pinocchio's model of the whole file with the joints of ``positions`` locked there."""
    full = pin.buildModelFromUrdf(str(path))
    q_ref = pin.neutral(full)
    ids = []
    for name, value in positions.items():
        jid = full.getJointId(name)
        q_ref[full.joints[jid].idx_q] = value
        ids.append(jid)
    return pin.buildReducedModel(full, ids, q_ref)


def assert_agrees_with_pinocchio(arm: exo.ArmModel, model: pin.Model, seed: int) -> None:
    """M(q) and g(q) of exo and pinocchio on random states inside the joint ranges."""
    assert list(model.names)[1:] == arm.joint_names
    data = model.createData()
    p = arm.params()
    rng = np.random.default_rng(seed)
    for _ in range(RNG_STATES):
        q = rng.uniform(p["lower"], p["upper"])
        m = pin.crba(model, data, q)
        assert rel_err(arm.mass_matrix(q), np.triu(m) + np.triu(m, 1).T) < 1e-9
        assert rel_err(arm.gravity(q), pin.computeGeneralizedGravity(model, data, q)) < 1e-9


ARM_LINKS = {"base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_link", "gripper_link"}


def test_arm_with_gripper_picked_by_tip_link_agrees_with_pinocchio():
    """The fingers beyond the tip are merged at 0: pinocchio's whole tree with them locked there."""
    path = DATA / "desk_arm_gripper.urdf"
    arm = exo.ArmModel.from_urdf(path, tip_link="gripper_link")
    assert arm.joint_names == ["shoulder_pan", "shoulder_lift", "elbow", "wrist_pitch"]
    fingers = {"finger_left_joint": 0.0, "finger_right_joint": 0.0}
    assert_agrees_with_pinocchio(arm, locked_model(path, fingers), 41)
    assert [(m.link, m.mass) for m in arm.merged_links if m.beyond_tip] == [
        ("finger_left_link", 0.015),
        ("finger_right_link", 0.015),
    ]
    # Without tip_link the chain ends at the branching gripper link, with a warning.
    with pytest.warns(exo.ModelWarning, match=r'<link name="gripper_link"> \(line \d+\): the chain branches'):
        default = exo.ArmModel.from_urdf(path)
    np.testing.assert_array_equal(default.mass_matrix(np.full(4, 0.3)), arm.mass_matrix(np.full(4, 0.3)))


def test_gripper_finger_locked_keeps_its_mass_like_pinocchio():
    path = DATA / "desk_arm_gripper.urdf"
    arm = exo.ArmModel.from_urdf(path, tip_link="finger_left_link", locked={"finger_left_joint": 0.012})
    reference = pin.buildModelFromXML(pruned(path, ARM_LINKS | {"finger_left_link"}))
    full = pin.buildReducedModel(
        reference, [reference.getJointId("finger_left_joint")], np.r_[np.zeros(4), 0.012]
    )
    assert_agrees_with_pinocchio(arm, full, 42)


def test_one_arm_of_the_bilateral_tree_with_its_wrist_locked_agrees_with_pinocchio():
    path = DATA / "bilateral_exo.urdf"
    left = [
        f"left_{j}" for j in ("shoulder_abduction", "shoulder_flexion", "shoulder_rotation", "elbow_flexion")
    ]
    locked = {j: 0.0 for j in left} | {"left_wrist_pronation": 0.0, "right_wrist_pronation": 0.2}
    reference = locked_model(path, locked)
    for base in (None, "right_shoulder_base"):  # the tilted shoulder base: gravity rotated into it
        arm = exo.ArmModel.from_urdf(
            path, base_link=base, tip_link="right_handle", locked={"right_wrist_pronation": 0.2}
        )
        assert [n.split("_", 1)[0] for n in arm.joint_names] == ["right"] * 4
        assert_agrees_with_pinocchio(arm, reference, 43)


def test_seven_joint_arm_reduced_by_locking_agrees_with_pinocchio():
    path = DATA / "arm7_rpy.urdf"
    names, params = parse_urdf(path)
    assert len(names) == 7 and params["mass"].shape == (7,)
    locked = {"arm7_joint3": 0.4, "arm7_joint5": -0.6, "arm7_joint7": 1.1}
    arm = exo.ArmModel.from_urdf(path, locked=locked)
    assert arm.joint_names == ["arm7_joint1", "arm7_joint2", "arm7_joint4", "arm7_joint6"]
    assert_agrees_with_pinocchio(arm, locked_model(path, locked), 44)
    assert exo.ArmModel.from_urdf(path).n_joints == 7  # unlocked: the whole 7-joint arm


def test_continuous_joints_with_limits_agree_with_the_revolute_file():
    path = DATA / "continuous_arm.urdf"
    with pytest.warns(exo.ModelWarning) as caught:
        exo.ArmModel.from_urdf(path)
    assert ["limits={'base_yaw': (lower, upper)}" in str(w.message) for w in caught] == [True, False]
    limits = {"base_yaw": (-3.0, 3.0), "wrist_roll": (-6.0, 6.0)}
    arm = exo.ArmModel.from_urdf(path, limits=limits)
    p = arm.params()
    np.testing.assert_array_equal(p["lower"], [-3.0, -1.5, -2.0, -6.0])
    np.testing.assert_array_equal(p["upper"], [3.0, 1.5, 2.0, 6.0])
    revolute = path.read_text().replace('type="continuous"', 'type="revolute"')
    revolute = revolute.replace('<limit velocity="2.0"', '<limit lower="-3.0" upper="3.0" velocity="2.0"')
    revolute = revolute.replace('<limit velocity="4.0"', '<limit lower="-6.0" upper="6.0" velocity="4.0"')
    assert_agrees_with_pinocchio(arm, pin.buildModelFromXML(revolute), 45)
    # limits also overrides a revolute joint's range; a wrong name lists the chain's joints.
    assert exo.ArmModel.from_urdf(path, limits=limits | {"elbow": (-1.0, 1.0)}).params()["upper"][2] == 1.0
    with urdf_error(
        "limits: 'wrist' is not a joint of the chain", "'base_yaw', 'shoulder', 'elbow', 'wrist_roll'"
    ):
        exo.ArmModel.from_urdf(path, limits=limits | {"wrist": (0.0, 1.0)})
    with urdf_error("locked: 'knee' is not a joint of the chain"):
        exo.ArmModel.from_urdf(path, limits=limits, locked={"knee": 0.0})


def test_one_joint_elbow_exoskeleton_agrees_with_pinocchio():
    """The binding models 4 joints; the 1-joint chain description is checked by hand here."""
    path = DATA / "elbow_exo.urdf"
    names, p = parse_urdf(path)
    assert names == ["elbow_flexion"]
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    axis, c, m, inertia = p["axis"][0], p["com"][0], p["mass"][0], p["inertia"][0]
    about_joint = inertia + m * (c @ c * np.eye(3) - np.outer(c, c))  # parallel-axis theorem
    frame = rpy_to_matrix(p["origin_rpy"][0])
    for q in np.linspace(p["lower"][0], p["upper"][0], 7):
        turned = frame @ pin.exp3(axis * q)
        gravity_torque = -(frame @ axis) @ np.cross(turned @ c, m * p["gravity"])
        assert rel_err(axis @ about_joint @ axis, pin.crba(model, data, np.array([q]))[0, 0]) < 1e-12
        assert abs(gravity_torque - pin.computeGeneralizedGravity(model, data, np.array([q]))[0]) < 1e-12


def test_tree_and_joint_type_messages():
    gripper = DATA / "desk_arm_gripper.urdf"
    # A tree that branches before any moving joint (two arms on one base) needs a tip_link.
    bilateral = DATA / "bilateral_exo.urdf"
    with urdf_error(str(bilateral), "branches", "tip_link", "'left_handle'", "'right_handle'"):
        exo.ArmModel.from_urdf(bilateral)
    with urdf_error('<joint name="finger_left_joint">', "'prismatic'", "lock it"):
        exo.ArmModel.from_urdf(gripper, tip_link="finger_left_link")
    with urdf_error("tip_link: no link 'gripper'", "'gripper_link'"):
        exo.ArmModel.from_urdf(gripper, tip_link="gripper")
    with urdf_error("expand it with xacro first (xacro FILE > FILE.urdf)"):
        exo.ArmModel.from_urdf(DATA / "arm.urdf.xacro")
    with pytest.raises(exo.ValidationError, match="locked: expected a dict"):
        exo.ArmModel.from_urdf(gripper, tip_link="gripper_link", locked=[("elbow", 0.0)])  # type: ignore[arg-type]
    with pytest.raises(exo.ValidationError, match=r"limits\['elbow'\]: expected a pair"):
        exo.ArmModel.from_urdf(gripper, tip_link="gripper_link", limits={"elbow": 1.0})  # type: ignore[dict-item]


def test_pinocchio_reference_file_is_current():
    """crates/exo-urdf/tests/integration/pinocchio.rs compares the 1-, 5- and 7-joint chains with this file."""
    import importlib.util
    import json

    script = pathlib.Path(__file__).parents[1] / "crates/exo-urdf/tests/golden/make_pinocchio_reference.py"
    spec = importlib.util.spec_from_file_location("make_pinocchio_reference", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    stored = json.loads(module.OUT.read_text())
    fresh = module.reference()
    assert stored.keys() == fresh.keys()
    for case, ref in fresh.items():
        assert stored[case]["joints"] == ref["joints"] and stored[case]["tip_link"] == ref["tip_link"]
        assert len(stored[case]["samples"]) == len(ref["samples"])
        for a, b in zip(stored[case]["samples"], ref["samples"]):
            for key in ("q", "M", "g"):
                np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-14, err_msg=f"{case} {key}")


# The lab_*.urdf files: published descriptions load as published (issue 29 item 1).


def test_lab_expanded_urdf_with_xacro_in_comments_agrees_with_pinocchio():
    path = DATA / "lab_expanded_exo.urdf"
    assert "<xacro:" in path.read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arm = exo.ArmModel.from_urdf(path)
    assert_agrees_with_pinocchio(arm, pin.buildModelFromUrdf(str(path)), 51)
    xacro = path.read_text().replace("<gazebo>", '<xacro:property name="l" value="1"/><gazebo>')
    with urdf_error("this is a xacro file (a <xacro:…> element at line 12)", "expand it with xacro first"):
        exo.ArmModel.from_urdf(xacro)


def test_lab_shoulder_through_massless_links_agrees_with_pinocchio():
    path = DATA / "lab_massless_shoulder.urdf"
    arm = exo.ArmModel.from_urdf(path)
    np.testing.assert_array_equal(arm.params()["mass"], [0.0, 0.0, 1.8, 1.1])
    assert_agrees_with_pinocchio(arm, pin.buildModelFromUrdf(str(path)), 52)


@pytest.mark.parametrize("jaw", [0.0, 0.5])
def test_lab_links_beyond_the_tip_merge_like_pinocchios_reduced_model(jaw):
    """The hand rest and gripper stator (fixed) and both jaws (revolute, the right one a mimic,
    merged at 0 like pinocchio's independent joint) beyond tip_link="flange": exo's merged
    model equals pinocchio's model of the whole tree with the jaw joints locked."""
    path = DATA / "lab_gripper_tip.urdf"
    locked = {"jaw_left_joint": jaw} if jaw else None
    arm = exo.ArmModel.from_urdf(path, tip_link="flange", locked=locked)
    beyond = [m for m in arm.merged_links if m.beyond_tip]
    assert [m.link for m in beyond] == ["hand_rest", "gripper_stator", "jaw_left", "jaw_right"]
    assert all(m.into == "j5_wrist_roll" for m in beyond)
    merged_mass = sum(m.mass for m in beyond)
    assert merged_mass == pytest.approx(0.94, abs=1e-15)
    assert arm.params()["mass"][-1] == pytest.approx(0.4 + merged_mass, abs=1e-15)
    reference = locked_model(path, {"jaw_left_joint": jaw, "jaw_right_joint": 0.0})
    assert_agrees_with_pinocchio(arm, reference, 53)
    assert float(np.sum(arm.params()["mass"])) == pytest.approx(pin.computeTotalMass(reference), rel=1e-14)


def test_lab_continuous_joints_default_and_given_ranges():
    path = DATA / "lab_continuous_joints.urdf"
    with pytest.warns(exo.ModelWarning) as caught:
        arm = exo.ArmModel.from_urdf(path)
    assert sorted(str(w.message).split("joint name=")[1][:12] for w in caught) == [
        '"base_yaw"> ',
        '"wrist_roll"',
    ]
    np.testing.assert_array_equal(arm.position_limits[0][[0, 4]], [-np.pi, -np.pi])
    revolute = path.read_text().replace('type="continuous"', 'type="revolute"')
    revolute = revolute.replace("<limit velocity", f'<limit lower="{-np.pi!r}" upper="{np.pi!r}" velocity')
    assert_agrees_with_pinocchio(arm, pin.buildModelFromXML(revolute), 54)


# Plausible numbers (issue 31 item 6): one table, checked by from_params and from_urdf.


def _params_with(**changes):
    arm = exo.ArmModel.from_urdf(DATA / "lab_expanded_exo.urdf")
    p = {k: np.array(v) for k, v in arm.params().items()}
    for key, (i, value) in changes.items():
        p[key][i] = value
    return arm.joint_names, p


@pytest.mark.parametrize(
    ("key", "value", "warns"),
    [
        ("effort", 2e4, True),
        ("effort", 1e6, False),
        ("velocity", 150.0, True),
        ("velocity", 1e6, False),
        ("upper", 13.0, True),
        ("upper", 1e6, False),
        ("mass", 2e3, True),
        ("mass", 1e6, False),
    ],
)
def test_implausible_numbers_are_warned_about_or_refused(key, value, warns):
    names, p = _params_with(**{key: (1, value)})
    quantity = {"upper": "range"}.get(key, key)
    if warns:
        with pytest.warns(exo.ModelWarning, match=rf"params: .*'shoulder_flexion'.*{quantity} "):
            exo.ArmModel.from_params(names, p)
    else:
        with pytest.raises(
            exo.ModelError, match=rf"params: .*'shoulder_flexion'.*{quantity} .*more than any arm"
        ):
            exo.ArmModel.from_params(names, p)
    if not warns:  # the same numbers in a URDF: a UrdfError naming the source, joint and element
        element = (
            r"the link moved by joint 'shoulder_flexion'"
            if key == "mass"
            else r"joint 'shoulder_flexion' <limit"
        )
        with pytest.raises(exo.UrdfError, match=rf"URDF string: {element}"):
            exo.ArmModel.from_urdf(to_urdf(names, p))


def test_a_zero_kg_arm_is_refused():
    names, p = _params_with()
    p["mass"][:] = 0.0
    with pytest.raises(exo.ModelError, match="total link mass of 0 kg"):
        exo.ArmModel.from_params(names, p)


# Files are bounded (issue 31 item 5).


def test_a_dtd_declaring_entities_is_refused_without_expanding_them():
    bomb = (
        '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY big "' + "x" * 100_000 + '">]>\n'
        '<robot name="r"><link name="a">' + "&big;" * 50_000 + "</link></robot>"
    )
    with urdf_error("the document type declaration at line 2 declares entities", "remove the <!DOCTYPE>"):
        exo.ArmModel.from_urdf(bomb)


# The peak is read from /proc/self/status (VmHWM, this process's own high-water mark):
# getrusage's ru_maxrss survives fork and exec, so a child of a large pytest process would
# report the parent's peak (858 MB once, in CI).
MEMORY_PROBE = """
import exo
xml = '<robot name="r"><link name="a">' + '<x/>' * 2_500_000 + '</link></robot>'
try:
    exo.ArmModel.from_urdf(xml)
except exo.UrdfError:
    pass
hwm = [line for line in open('/proc/self/status') if line.startswith('VmHWM:')][0]
print(len(xml), int(hwm.split()[1]) * 1024)
"""


def test_a_10_mb_urdf_stays_within_100_mb_plus_20_times_its_size():
    """2.5 million elements in 10 MB, the most nodes a 10 MB file holds (measured: 242 MB peak
    for the whole process, Python and numpy included)."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", MEMORY_PROBE], capture_output=True, text=True, check=True)
    size, peak = (int(x) for x in out.stdout.split())
    assert size >= 10_000_000
    assert peak <= 100e6 + 20 * size, (size, peak)


# The CLI's arm options (exo info, exo run; exo check and exo tune use the same helper).


def test_cli_info_takes_limits_and_locked_and_lists_merged_links(capsys):
    from exo.cli import main

    path = str(DATA / "lab_continuous_joints.urdf")
    assert main(["info", "--urdf", path, "--limits", "base_yaw=-1.5:1.5", "--limits", "wrist_roll=-3:3"]) == 0
    out, err = capsys.readouterr()
    assert "[[-1.5, 1.5], [-1.7, 1.7], [-2.3, 2.3], [-1.8, 1.8], [-3.0, 3.0]]" in out
    assert "warning" not in err
    assert main(["info", "--urdf", path]) == 0
    out, err = capsys.readouterr()
    assert err.count("exo: warning: ") == 2 and "--limits base_yaw=LOWER:UPPER" in err
    gripper = str(DATA / "lab_gripper_tip.urdf")
    assert main(["info", "--urdf", gripper, "--tip-link", "flange", "--locked", "jaw_left_joint=0.5"]) == 0
    out, _ = capsys.readouterr()
    assert (
        "merged beyond the tip (0.94 kg): hand_rest 0.37 kg into j5_wrist_roll, gripper_stator 0.45 kg" in out
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--limits", "base_yaw=-1"], "--limits: expected JOINT=LOWER:UPPER (rad), got 'base_yaw=-1'"),
        (["--limits", "base_yaw"], "--limits: expected JOINT=VALUE, got 'base_yaw'"),
        (["--limits", "base_yaw=a:1"], "--limits base_yaw=...: expected a finite number of rad, got 'a'"),
        (
            ["--limits", "base_yaw=-1:1", "--limits", "base_yaw=-2:2"],
            "--limits: joint 'base_yaw' given twice",
        ),
        (["--locked", "elbow=nan"], "--locked elbow=...: expected a finite number of rad, got 'nan'"),
        (["--limits", "knee=-1:1"], "limits: 'knee' is not a joint of the chain"),
        (["--limits", "elbow=1:-1"], "lower < upper"),
    ],
)
def test_cli_arm_options_name_the_flag(capsys, argv, message):
    from exo.cli import main

    assert main(["info", "--urdf", str(DATA / "lab_continuous_joints.urdf"), *argv]) == 2
    assert message in capsys.readouterr().err


def test_cli_arm_options_need_urdf(capsys):
    from exo.cli import build_parser, main, urdf_arm_options

    assert main(["info", "--locked", "SR=0"]) == 2
    assert "--locked: selects the chain of a URDF; expected it with --urdf FILE" in capsys.readouterr().err
    args = build_parser().parse_args(["info", "--urdf", "x.urdf", "--locked", "a=0.5", "--limits", "b=-1:2"])
    assert urdf_arm_options(args) == {
        "base_link": None,
        "tip_link": None,
        "locked": {"a": 0.5},
        "limits": {"b": (-1.0, 2.0)},
    }
