#!/usr/bin/env python3
"""Checks the [human_map] signs of a walkmimic sidecar against its URDF.

usage: check_signs.py ROBOT.toml [URDF]

Starting from the all-zero leg pose (held joints at their held angles, base
at the origin, upright), each leg joint is moved alone by
    dq = sign * 0.05 rad,
i.e. by a positive change of the human angle it is mapped to. The sole frame
must then move or turn the way that human DoF says (world +x forward,
+y left, +z up; "medial" is +y for the right leg, -y for the left):
    hip_flexion            sole moves forward            (dx > 0)
    hip_abduction          sole moves away from midline  (lateral dy > 0)
    hip_internal_rotation  toes turn toward the midline  (sole x axis gains medial y)
    knee_flexion           sole moves backward           (dx < 0)
    ankle_dorsiflexion     toes go up                    (sole x axis gains +z)
    ankle_inversion        sole turns toward the midline (sole normal -z gains medial y)
Each measure must exceed 1e-3 (a clear effect, not round-off).
Exit status 0 when every sign holds; 1 with the failing joints otherwise.
"""

import sys

import numpy as np
import pinocchio as pin

from sidecar_model import Robot, SidecarError, die

STEP = 0.05
THRESHOLD = 1e-3


def measure(dof, medial, p0, R0, p1, R1):
    dp = p1 - p0
    if dof == "hip_flexion":
        return dp[0]
    if dof == "hip_abduction":
        return -medial * dp[1]
    if dof == "hip_internal_rotation":
        return medial * (R1[1, 0] - R0[1, 0])
    if dof == "knee_flexion":
        return -dp[0]
    if dof == "ankle_dorsiflexion":
        return R1[2, 0] - R0[2, 0]
    if dof == "ankle_inversion":
        return medial * (-(R1[1, 2] - R0[1, 2]))
    raise SidecarError(f"unknown human DoF {dof!r}")


def sole_pose(robot, q, frame):
    m, d = robot.model, robot.data
    pin.framesForwardKinematics(m, d, q)
    M = d.oMf[m.getFrameId(frame)]
    return M.translation.copy(), M.rotation.copy()


def main(argv):
    if len(argv) not in (2, 3):
        die(__doc__.strip().splitlines()[2])
    try:
        robot = Robot(argv[1], argv[2] if len(argv) == 3 else None)
    except (SidecarError, KeyError, OSError) as e:
        die(str(e))
    hm = robot.sidecar["human_map"]
    q_zero = np.zeros(12)
    failures = []
    for k, name in enumerate(robot.leg_joints):
        side = 0 if k < 6 else 1
        medial = 1.0 if side == 0 else -1.0
        frame = robot.sole_frames[side]
        entry = hm[name]
        dof, sign = entry["human"], float(entry["sign"])
        q0 = robot.q_full(np.zeros(3), np.eye(3), q_zero)
        p0, R0 = sole_pose(robot, q0, frame)
        # step from 0 to +dq; if that leaves the joint range (0 is often a
        # limit, e.g. a knee), step from -dq to 0 instead
        dq = np.zeros(12)
        dq[k] = sign * STEP
        lo, hi = robot.leg_limits()
        base_q = np.clip(q_zero, lo, hi)
        if not (lo[k] <= base_q[k] + dq[k] <= hi[k]):
            base_q[k] = base_q[k] - dq[k]
            q0 = robot.q_full(np.zeros(3), np.eye(3), base_q)
            p0, R0 = sole_pose(robot, q0, frame)
        q1 = robot.q_full(np.zeros(3), np.eye(3), base_q + dq)
        p1, R1 = sole_pose(robot, q1, frame)
        value = measure(dof, medial, p0, R0, p1, R1)
        ok = value > THRESHOLD
        print(f"{'ok  ' if ok else 'FAIL'} {name:>20s} -> {dof:<22s} sign {sign:+.0f}: measure {value:+.5f}")
        if not ok:
            failures.append(name)
    if failures:
        print(f"sign check failed for: {', '.join(failures)}", file=sys.stderr)
        return 1
    print(f"all 12 human_map signs of {robot.name} agree with {robot.urdf_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
