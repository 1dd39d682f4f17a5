#!/usr/bin/env python3
"""Golden kinematics of a walkmimic robot, computed with pinocchio.

usage: make_golden.py ROBOT.toml URDF OUT.json [--cases N] [--seed S]

Loads URDF in pinocchio with a free-flyer root and, for N random
configurations (base position uniform in [-1, 1]^3 m, base orientation a
uniformly random unit quaternion, the 12 leg angles of the sidecar uniform
within their URDF limits, every held joint at its held angle), writes the
mass, COM, COM Jacobian, centroidal momentum matrix and the pose and Jacobian
of the sole frames, the base link and the links the soles are fixed to.

Conventions (they differ from pinocchio's defaults):
  * base orientation: body-to-world (world_from_base), quaternion w x y z;
  * the velocity vector has 18 entries: linear velocity of the base-frame
    origin in world axes (3), angular velocity of the base in world axes (3),
    the 12 leg joint velocities in sidecar order; held joints have no column;
  * frame Jacobian rows: linear velocity of the frame origin in world axes,
    then angular velocity in world axes (pinocchio LOCAL_WORLD_ALIGNED);
  * COM Jacobian: d(COM in world)/d(velocity vector);
  * centroidal matrix: rows linear momentum, angular momentum about the COM,
    both in world axes;
  * frame quaternions are w x y z with w >= 0.
Pinocchio's free-flyer velocity is [R^T v; R^T omega] (R = world_from_base),
so its 6 base columns are right-multiplied by blockdiag(R^T, R^T).

Every case is checked against central finite differences of plain forward
kinematics (base moved along world axes, base turned about world axes, leg
angles changed); the angular momentum is rebuilt body by body from the link
inertias. The script aborts if any entry disagrees by more than 1e-6.
"""

import argparse
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from sidecar_model import Robot, SidecarError, die, sha256_file

FD_STEP = 1e-5
FD_TOL = 1e-6


def quat_wxyz(R):
    c = pin.Quaternion(R).coeffs()  # x y z w
    w = np.array([c[3], c[0], c[1], c[2]])
    if w[0] < 0:
        w = -w
    return w


def random_rotation(rng):
    while True:
        v = rng.normal(size=4)
        n = np.linalg.norm(v)
        if n > 1e-3:
            break
    w, x, y, z = v / n
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    return np.array([w, x, y, z]), pin.Quaternion(w, x, y, z).toRotationMatrix()


class Evaluator:
    def __init__(self, robot, frames):
        self.r = robot
        self.frames = frames
        self.fids = [robot.model.getFrameId(f) for f in frames]

    def poses(self, p, R, q_legs):
        """Plain forward kinematics: frame poses, COM, per-body world COM and rotation."""
        r = self.r
        m, d = r.model, r.data
        q = r.q_full(p, R, q_legs)
        pin.forwardKinematics(m, d, q)
        pin.updateFramePlacements(m, d)
        fr = [(d.oMf[i].translation.copy(), d.oMf[i].rotation.copy()) for i in self.fids]
        bodies = []
        total = 0.0
        mc = np.zeros(3)
        for j in range(1, m.njoints):
            I = m.inertias[j]
            M = d.oMi[j]
            c = M.act(I.lever)
            bodies.append((I.mass, c.copy(), M.rotation.copy(), I.inertia.copy()))
            total += I.mass
            mc += I.mass * c
        return fr, mc / total, bodies, total

    def analytic(self, p, R, q_legs):
        r = self.r
        m, d = r.model, r.data
        q = r.q_full(p, R, q_legs)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        out = {}
        for name, fid in zip(self.frames, self.fids):
            J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            M = d.oMf[fid]
            out[name] = (M.translation.copy(), M.rotation.copy(), r.to_ours(J, R))
        com = pin.centerOfMass(m, d, q).copy()
        jcom = r.to_ours(pin.jacobianCenterOfMass(m, d, q), R)
        ag = r.to_ours(pin.computeCentroidalMap(m, d, q), R)
        mass = pin.computeTotalMass(m)
        return out, com, jcom, ag, mass

    def finite_differences(self, p, R, q_legs):
        """Central differences along each of the 18 velocity directions."""
        nf = len(self.frames)
        Jf = [np.zeros((6, 18)) for _ in range(nf)]
        Jc = np.zeros((3, 18))
        Ag = np.zeros((6, 18))
        _, com0, bodies0, mass = self.poses(p, R, q_legs)
        h = FD_STEP
        for k in range(18):
            res = []
            for s in (+h, -h):
                dp = np.zeros(3)
                dw = np.zeros(3)
                dq = np.zeros(12)
                if k < 3:
                    dp[k] = s
                elif k < 6:
                    dw[k - 3] = s
                else:
                    dq[k - 6] = s
                res.append(self.poses(p + dp, pin.exp3(dw) @ R, q_legs + dq))
            (fp, cp, bp, _), (fm, cm, bm, _) = res
            for i in range(nf):
                Jf[i][0:3, k] = (fp[i][0] - fm[i][0]) / (2 * h)
                Jf[i][3:6, k] = pin.log3(fp[i][1] @ fm[i][1].T) / (2 * h)
            Jc[:, k] = (cp - cm) / (2 * h)
            lin = np.zeros(3)
            ang = np.zeros(3)
            for (mi, c0, R0, I0), (_, c1, R1, _), (_, c2, R2, _) in zip(bodies0, bp, bm):
                vc = (c1 - c2) / (2 * h)
                om = pin.log3(R1 @ R2.T) / (2 * h)
                lin += mi * vc
                ang += mi * np.cross(c0 - com0, vc) + R0 @ I0 @ R0.T @ om
            Ag[0:3, k] = lin
            Ag[3:6, k] = ang
        return Jf, Jc, Ag, com0, mass


def urdf_mass_sum(path):
    root = ET.parse(path).getroot()
    total = 0.0
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is not None and inertial.find("mass") is not None:
            total += float(inertial.find("mass").get("value"))
    return total


def check(label, a, b):
    err = float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
    if not err <= FD_TOL:
        raise AssertionError(f"{label}: analytic and finite-difference values differ by {err:.3e} > {FD_TOL}")
    return err


def fmt(obj, indent=0):
    """JSON with one matrix row per line."""
    pad = " " * indent
    if isinstance(obj, dict):
        items = [f'{pad}  {json.dumps(k)}: {fmt(v, indent + 2).lstrip()}' for k, v in obj.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list) and obj and isinstance(obj[0], list) and not isinstance(obj[0][0], list):
        rows = [pad + "  " + json.dumps(r) for r in obj]
        return pad + "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    if isinstance(obj, list) and obj and isinstance(obj[0], dict):
        return pad + "[\n" + ",\n".join(fmt(v, indent + 2) for v in obj) + "\n" + pad + "]"
    return pad + json.dumps(obj)


def tolist(a):
    return [float(x) for x in a] if np.ndim(a) == 1 else [[float(x) for x in row] for row in a]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("sidecar")
    ap.add_argument("urdf")
    ap.add_argument("out")
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv[1:])
    if a.cases < 1:
        die(f"--cases must be >= 1, got {a.cases}")
    try:
        robot = Robot(a.sidecar, a.urdf)
    except (SidecarError, KeyError, OSError) as e:
        die(str(e))

    mass_xml = urdf_mass_sum(a.urdf)
    mass_pin = pin.computeTotalMass(robot.model)
    if abs(mass_xml - mass_pin) > 1e-9:
        die(f"pinocchio mass {mass_pin} differs from the URDF's sum of link masses {mass_xml}")

    frames = [robot.sole_frames[0], robot.sole_frames[1], robot.base_frame] + robot.foot_frames
    ev = Evaluator(robot, frames)
    rng = np.random.default_rng(a.seed)
    lo, hi = robot.leg_limits()
    cases = []
    worst = 0.0
    for n in range(a.cases):
        p = rng.uniform(-1.0, 1.0, size=3)
        qw, R = random_rotation(rng)
        q_legs = rng.uniform(lo, hi)
        fr, com, jcom, ag, mass = ev.analytic(p, R, q_legs)
        Jf, Jc, Ag, com_fd, mass_fd = ev.finite_differences(p, R, q_legs)
        try:
            worst = max(worst, check(f"case {n} COM", com, com_fd))
            worst = max(worst, check(f"case {n} mass", mass, mass_fd))
            worst = max(worst, check(f"case {n} COM Jacobian", jcom, Jc))
            worst = max(worst, check(f"case {n} centroidal matrix", ag, Ag))
            for i, name in enumerate(frames):
                worst = max(worst, check(f"case {n} Jacobian of {name}", fr[name][2], Jf[i]))
        except AssertionError as e:
            die(str(e))
        case = {
            "base_position": tolist(p),
            "base_quaternion_wxyz": tolist(qw),
            "q": tolist(q_legs),
            "mass": float(mass),
            "com": tolist(com),
            "com_jacobian": tolist(jcom),
            "centroidal_matrix": tolist(ag),
            "frames": {
                name: {
                    "position": tolist(fr[name][0]),
                    "quaternion_wxyz": tolist(quat_wxyz(fr[name][1])),
                    "rotation": tolist(fr[name][1]),
                    "jacobian": tolist(fr[name][2]),
                }
                for name in frames
            },
        }
        cases.append(case)

    doc = {
        "robot": robot.name,
        "urdf_file": os.path.basename(a.urdf),
        "urdf_sha256": sha256_file(a.urdf),
        "pinocchio_version": pin.__version__,
        "generator": "tests/golden/make_golden.py",
        "seed": a.seed,
        "joint_order": robot.leg_joints,
        "cases": cases,
    }
    with open(a.out, "w") as f:
        f.write(fmt(doc) + "\n")
    print(
        f"{a.out}: {a.cases} cases of {robot.name}, frames {frames}, "
        f"mass {mass_pin:.6f} kg, worst finite-difference mismatch {worst:.2e} (tolerance {FD_TOL:.0e})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
