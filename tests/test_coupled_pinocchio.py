"""Issue 32: the coupled plant (device alone + human arm + cuffs) of exo-core checked against an
independent model of the same coupling.

``cargo run -p exo-core --example coupled_states`` writes the two chains (the default device and a
misaligned human arm: centre offsets and axis tilts), the cuffs, 25 random strained states with
torques, and exo-core's coupled accelerations and energies. Here the two chains are built in
pinocchio (joint by joint, not from exo's URDF), the cuff *spring* forces are the gradient of the
cuff energy by central differences (the energy written from pinocchio's poses and its SO(3) log,
not from exo's wrench formula), the cuff *damping* forces go through pinocchio's Jacobians, and
pinocchio's ABA gives the accelerations. (The example is run as ``cargo run --example
coupled_states``, the README's ``cargo test --workspace`` build: see ``cargo_example.py``.)
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cargo_example import cargo_example

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parent.parent


def build(chain: dict) -> pin.Model:
    model = pin.Model()
    model.gravity.linear = np.array(chain["gravity"])
    parent = 0
    for i, j in enumerate(chain["joints"]):
        placement = pin.SE3(pin.rpy.rpyToMatrix(*j["origin_rpy"]), np.array(j["origin_xyz"]))
        axis = np.array(j["axis"]) / np.linalg.norm(j["axis"])
        jid = model.addJoint(parent, pin.JointModelRevoluteUnaligned(axis), placement, f"j{i}")
        inertia = np.array(j["inertia"]).reshape(3, 3)
        model.appendBodyToJoint(jid, pin.Inertia(j["mass"], np.array(j["com"]), inertia), pin.SE3.Identity())
        parent = jid
    return model


class Coupling:
    """The two chains and the cuffs, strapped at q = 0 (the human frame H is where the device
    frame D is there)."""

    def __init__(self, data: dict):
        self.dev = build(data["device"])
        self.hum = build(data["human"])
        self.dd, self.dh = self.dev.createData(), self.hum.createData()
        self.friction = [
            (j["viscous"], j["coulomb"], j["coulomb_velocity"]) for j in data["device"]["joints"]
        ]
        self.cuffs = data["cuffs"]
        pin.forwardKinematics(self.dev, self.dd, np.zeros(self.dev.nq))
        pin.forwardKinematics(self.hum, self.dh, np.zeros(self.hum.nq))
        self.human_side = []
        for c in self.cuffs:
            od = self.dd.oMi[c["device_link"] + 1]
            d_frame = pin.SE3(od.rotation, od.act(np.array(c["position"])))
            self.human_side.append(self.dh.oMi[c["human_link"] + 1].inverse() * d_frame)

    def frames(self, qd, qh):
        pin.forwardKinematics(self.dev, self.dd, qd)
        pin.forwardKinematics(self.hum, self.dh, qh)
        out = []
        for c, hs in zip(self.cuffs, self.human_side):
            od = self.dd.oMi[c["device_link"] + 1]
            oh = self.dh.oMi[c["human_link"] + 1] * hs
            out.append((od.rotation, od.act(np.array(c["position"])), oh.rotation, oh.translation))
        return out

    def cuff_energy(self, qd, qh) -> float:
        v = 0.0
        for c, (rd, pd, rh, ph) in zip(self.cuffs, self.frames(qd, qh)):
            local = rd.T @ (ph - pd)
            v += 0.5 * local @ (np.array(c["stiffness"]) * local)
            phi = pin.log3(rd.T @ rh)
            theta = np.linalg.norm(phi)
            if theta > 0:
                u = phi / theta
                v += (1 - np.cos(theta)) * (u @ (np.array(c["rotational_stiffness"]) * u))
        return v

    def spring_forces(self, qd, qh, h=1e-5):
        """−∂V/∂q of the cuff energy, device then human, by central differences."""
        x = np.concatenate([qd, qh])
        n = len(qd)
        g = np.zeros_like(x)
        for i in range(len(x)):
            e = np.zeros_like(x)
            e[i] = h
            xp, xm = x + e, x - e
            g[i] = (self.cuff_energy(xp[:n], xp[n:]) - self.cuff_energy(xm[:n], xm[n:])) / (2 * h)
        return -g[:n], -g[n:]

    @staticmethod
    def point_jacobians(model, data, link, point):
        jac = pin.getJointJacobian(model, data, link + 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        origin = data.oMi[link + 1].translation
        jw = jac[3:]
        jp = jac[:3] - pin.skew(point - origin) @ jw
        return jp, jw

    def damping_forces(self, qd, vd, qh, vh):
        pin.computeJointJacobians(self.dev, self.dd, qd)
        pin.computeJointJacobians(self.hum, self.dh, qh)
        frames = self.frames(qd, qh)
        qdev, qhum = np.zeros(len(qd)), np.zeros(len(qh))
        for c, (rd, _pd, _rh, ph) in zip(self.cuffs, frames):
            jpd, jwd = self.point_jacobians(self.dev, self.dd, c["device_link"], ph)
            jph, jwh = self.point_jacobians(self.hum, self.dh, c["human_link"], ph)
            ct = rd @ np.diag(c["damping"]) @ rd.T
            cr = rd @ np.diag(c["rotational_damping"]) @ rd.T
            f = ct @ (jph @ vh - jpd @ vd)  # on the device; −f on the human
            t = cr @ (jwh @ vh - jwd @ vd)
            qdev += jpd.T @ f + jwd.T @ t
            qhum -= jph.T @ f + jwh.T @ t
        return qdev, qhum

    def accelerations(self, s):
        qd, vd, qh, vh = (np.array(s[k]) for k in ("qd_q", "qd_v", "qh_q", "qh_v"))
        sd, sh = self.spring_forces(qd, qh)
        dd, dh = self.damping_forces(qd, vd, qh, vh)
        fric = np.array([b * v + c * np.tanh(v / cv) for (b, c, cv), v in zip(self.friction, vd)])
        tau_d = np.array(s["tau_device"]) - fric + sd + dd
        tau_h = np.array(s["tau_human"]) + sh + dh
        ad = pin.aba(self.dev, self.dev.createData(), qd, vd, tau_d)
        ah = pin.aba(self.hum, self.hum.createData(), qh, vh, tau_h)
        return ad, ah

    def energy(self, s) -> float:
        qd, vd, qh, vh = (np.array(s[k]) for k in ("qd_q", "qd_v", "qh_q", "qh_v"))
        e = 0.0
        for model, q, v in ((self.dev, qd, vd), (self.hum, qh, vh)):
            data = model.createData()
            e += pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)
        return e + self.cuff_energy(qd, qh)


@pytest.fixture(scope="module")
def example() -> dict:
    proc = subprocess.run(
        cargo_example("coupled_states"),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_coupled_accelerations_match_an_independent_pinocchio_model(example):
    model = Coupling(example)
    worst = 0.0
    strained = 0
    for s in example["states"]:
        ad, ah = model.accelerations(s)
        rust = np.concatenate([s["acc_device"], s["acc_human"]])
        ours = np.concatenate([ad, ah])
        err = np.abs(rust - ours) / np.maximum(1.0, np.abs(ours))
        worst = max(worst, float(err.max()))
        strained += s["cuff_energy"] > 0.1
        np.testing.assert_allclose(rust, ours, rtol=1e-6, atol=1e-6)
    # The check is not vacuous: the states strain the cuffs (cuff energy above 0.1 J in most).
    assert strained >= 20, strained
    print(f"largest |Δq̈| / max(1, |q̈|) over {len(example['states'])} states: {worst:.2e}")


def test_coupled_energy_matches_pinocchio(example):
    model = Coupling(example)
    for s in example["states"]:
        assert model.energy(s) == pytest.approx(s["energy"], rel=1e-10, abs=1e-10)
        qd, qh = np.array(s["qd_q"]), np.array(s["qh_q"])
        assert model.cuff_energy(qd, qh) == pytest.approx(s["cuff_energy"], rel=1e-10, abs=1e-12)
