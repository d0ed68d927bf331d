"""Description files of the kinds a lab brings to ``exo check`` (issue 29), written here from
public figures (masses, lengths, limits of the arm classes; no file is copied): a light desk arm,
a 6-joint collaborative arm, a coupled 5-joint chain, a shoulder with gimbal lock inside its
ranges, a 7-joint arm with slow velocity limits, a 2-joint planar arm and a 3-joint wrist of
light joints. :func:`urdf` writes the URDF text; :data:`LAB_ARMS` names them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Link:
    """One joint and the link it moves: ``axis``, the joint origin ``xyz`` (m) and ``rpy`` (rad)
    in the parent link, the link's ``mass`` (kg), ``com`` (m) and principal inertia ``inertia``
    (kg·m², about the COM), the joint's range (rad), velocity (rad/s) and effort (N·m) limits,
    and its viscous ``damping`` (N·m·s/rad)."""

    axis: tuple[float, float, float]
    xyz: tuple[float, float, float]
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    effort: float
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    damping: float = 0.0


def _rod(mass: float, length: float, radius: float, along: str = "z") -> tuple[float, float, float]:
    """Principal inertia of a solid cylinder of ``mass`` along axis ``along``."""
    axial = 0.5 * mass * radius**2
    side = mass * (3 * radius**2 + length**2) / 12
    return {"x": (axial, side, side), "y": (side, axial, side), "z": (side, side, axial)}[along]


def urdf(name: str, links: list[Link]) -> str:
    """The URDF of a serial chain ``base`` → ``link1`` … ``linkN``, joints ``joint1`` … ``jointN``."""
    v = lambda t: " ".join(f"{x:.6g}" for x in t)  # noqa: E731
    out = [f'<robot name="{name}">', '  <link name="base"/>']
    for k, ln in enumerate(links, 1):
        parent = "base" if k == 1 else f"link{k - 1}"
        ixx, iyy, izz = ln.inertia
        out += [
            f'  <joint name="joint{k}" type="revolute">',
            f'    <parent link="{parent}"/><child link="link{k}"/>',
            f'    <origin xyz="{v(ln.xyz)}" rpy="{v(ln.rpy)}"/><axis xyz="{v(ln.axis)}"/>',
            f'    <limit lower="{ln.lower:.6g}" upper="{ln.upper:.6g}" velocity="{ln.velocity:.6g}" effort="{ln.effort:.6g}"/>',
            *([f'    <dynamics damping="{ln.damping:.6g}"/>'] if ln.damping else []),
            "  </joint>",
            f'  <link name="link{k}"><inertial><origin xyz="{v(ln.com)}"/><mass value="{ln.mass:.6g}"/>',
            f'    <inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/></inertial></link>',
        ]
    out.append("</robot>")
    return "\n".join(out) + "\n"


Z, Y, X = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)
PI = 3.14159265

#: A light 4-joint desk arm (≈ 1 kg moving, hobby servos: 1.5–4 N·m, 5 rad/s).
DESK4 = [
    Link(Z, (0, 0, 0.05), 0.30, (0, 0, 0.03), _rod(0.30, 0.06, 0.03), -2.6, 2.6, 5.0, 4.0),
    Link(Y, (0, 0, 0.06), 0.25, (0, 0, 0.08), _rod(0.25, 0.16, 0.02), -1.6, 1.6, 5.0, 4.0),
    Link(Y, (0, 0, 0.16), 0.15, (0, 0, 0.07), _rod(0.15, 0.14, 0.015), -2.0, 2.0, 5.0, 2.5),
    Link(Y, (0, 0, 0.14), 0.08, (0, 0, 0.04), _rod(0.08, 0.08, 0.015), -1.8, 1.8, 6.0, 1.5),
]
#: A 6-joint collaborative arm (5 kg payload class: link masses 3.7, 8.4, 2.3, 1.2, 1.2, 0.2 kg,
#: upper arm 0.425 m, forearm 0.39 m, 150 / 28 N·m, 3.1 rad/s).
COBOT6 = [
    Link(Z, (0, 0, 0.089), 3.7, (0, 0, 0), _rod(3.7, 0.1, 0.06), -PI, PI, 3.1, 150.0),
    Link(Y, (0, 0.136, 0), 8.4, (0, 0, 0.21), _rod(8.4, 0.425, 0.05), -PI, PI, 3.1, 150.0),
    Link(Y, (0, -0.12, 0.425), 2.3, (0, 0, 0.2), _rod(2.3, 0.39, 0.04), -PI, PI, 3.1, 150.0),
    Link(Y, (0, 0, 0.392), 1.2, (0, 0.09, 0), _rod(1.2, 0.1, 0.04, "y"), -PI, PI, 3.2, 28.0),
    Link(Z, (0, 0.093, 0), 1.2, (0, 0, 0.09), _rod(1.2, 0.1, 0.04), -PI, PI, 3.2, 28.0),
    Link(Y, (0, 0, 0.095), 0.2, (0, 0.06, 0), _rod(0.2, 0.03, 0.04, "y"), -PI, PI, 3.2, 28.0),
]
#: A coupled 5-joint chain: an offset elbow, two parallel pitches and a roll that carries mass off
#: its axis, so that M couples strongly (M_ii / M_eff ≫ 1 at some postures).
COUPLED5 = [
    Link(Z, (0, 0, 0.1), 1.5, (0.05, 0, 0.05), _rod(1.5, 0.1, 0.05), -2.5, 2.5, 3.0, 40.0),
    Link(Y, (0.05, 0, 0.1), 1.2, (0.15, 0, 0), _rod(1.2, 0.3, 0.03, "x"), -1.5, 1.5, 3.0, 40.0),
    Link(Y, (0.3, 0, 0), 0.8, (0.12, 0, 0), _rod(0.8, 0.25, 0.025, "x"), -2.2, 2.2, 3.0, 20.0),
    Link(X, (0.25, 0, 0), 0.4, (0.04, 0.03, 0), _rod(0.4, 0.08, 0.02, "x"), -2.5, 2.5, 4.0, 8.0),
    Link(Y, (0.08, 0, 0), 0.2, (0.05, 0, 0), _rod(0.2, 0.1, 0.02, "x"), -1.8, 1.8, 4.0, 4.0),
]
#: A 3-DOF shoulder (roll x, pitch y, yaw z, intersecting axes, through two nearly massless links
#: as a humanoid's shoulder) whose pitch range passes ±π/2, where the roll and yaw axes align
#: (gimbal lock), then an elbow.
GIMBAL4 = [
    Link(X, (0, 0, 0), 0.01, (0, 0, 0), (1e-6, 1e-6, 1e-6), -1.5, 1.5, 3.0, 40.0),
    Link(Y, (0, 0, 0), 0.01, (0, 0, 0), (1e-6, 1e-6, 1e-6), -2.0, 2.0, 3.0, 40.0),
    Link(Z, (0, 0, 0), 2.0, (0, 0, -0.14), _rod(2.0, 0.28, 0.045), -1.5, 1.5, 3.0, 40.0),
    Link(Y, (0, 0, -0.28), 1.2, (0, 0, -0.12), _rod(1.2, 0.25, 0.035), 0.0, 2.4, 3.0, 20.0),
]
#: A 7-joint arm with slow velocity limits (1.2 rad/s) on heavy proximal joints.
SLOW7 = [
    Link(Z, (0, 0, 0.15), 2.5, (0, 0, 0.05), _rod(2.5, 0.15, 0.05), -2.8, 2.8, 1.2, 80.0),
    Link(Y, (0, 0, 0.15), 2.5, (0, 0, 0.1), _rod(2.5, 0.2, 0.05), -1.7, 1.7, 1.2, 80.0),
    Link(Z, (0, 0, 0.2), 2.0, (0, 0, 0.12), _rod(2.0, 0.25, 0.04), -2.8, 2.8, 1.5, 50.0),
    Link(Y, (0, 0, 0.25), 1.5, (0, 0, 0.1), _rod(1.5, 0.2, 0.04), -2.0, 2.0, 1.5, 50.0),
    Link(Z, (0, 0, 0.2), 1.0, (0, 0, 0.08), _rod(1.0, 0.16, 0.03), -2.8, 2.8, 2.5, 12.0),
    Link(Y, (0, 0, 0.16), 0.6, (0, 0, 0.04), _rod(0.6, 0.08, 0.03), -2.0, 2.0, 2.5, 12.0),
    Link(Z, (0, 0, 0.08), 0.3, (0, 0, 0.02), _rod(0.3, 0.04, 0.03), -2.8, 2.8, 3.0, 12.0),
]
#: A 2-joint planar arm in a vertical plane (an elbow orthosis with a shoulder).
PLANAR2 = [
    Link(Y, (0, 0, 0), 2.0, (0, 0, -0.15), _rod(2.0, 0.3, 0.04), -1.0, 2.5, 4.0, 40.0),
    Link(Y, (0, 0, -0.3), 1.2, (0, 0, -0.13), _rod(1.2, 0.26, 0.035), 0.0, 2.4, 4.0, 20.0),
]
#: A 3-joint wrist of light joints (≈ 1e-4 kg·m²) with viscous friction in its drives.
WRIST3 = [
    Link(Z, (0, 0, 0), 0.25, (0, 0, 0.02), _rod(0.25, 0.05, 0.03), -1.5, 1.5, 6.0, 3.0, damping=0.02),
    Link(X, (0, 0, 0.05), 0.15, (0, 0, 0.03), _rod(0.15, 0.06, 0.02), -1.2, 1.2, 6.0, 2.0, damping=0.02),
    Link(Y, (0, 0, 0.06), 0.1, (0, 0, 0.03), _rod(0.1, 0.06, 0.02), -1.0, 1.0, 6.0, 2.0, damping=0.01),
]

#: name -> links of each lab arm.
LAB_ARMS: dict[str, list[Link]] = {
    "desk4": DESK4,
    "cobot6": COBOT6,
    "coupled5": COUPLED5,
    "gimbal4": GIMBAL4,
    "slow7": SLOW7,
    "planar2": PLANAR2,
    "wrist3": WRIST3,
}


def load(name: str) -> object:
    """The :class:`exo.ArmModel` of lab arm ``name`` (from its URDF text)."""
    import exo

    return exo.ArmModel.from_urdf(urdf(name, LAB_ARMS[name]))
