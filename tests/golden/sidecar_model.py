"""Shared helpers of the golden-value scripts: read a walkmimic sidecar
(robots/*.toml), build the pinocchio model of its URDF with a free-flyer root,
and check the sidecar against the URDF.

Used by make_golden.py and check_signs.py; not part of the Rust build.
"""

import hashlib
import os
import sys

try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore

import numpy as np
import pinocchio as pin

HUMAN_DOFS = (
    "hip_flexion",
    "hip_abduction",
    "hip_internal_rotation",
    "knee_flexion",
    "ankle_dorsiflexion",
    "ankle_inversion",
)


class SidecarError(Exception):
    """The sidecar and the URDF do not fit together."""


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


class Robot:
    """A sidecar plus its pinocchio model (free-flyer root)."""

    def __init__(self, sidecar_path, urdf_path=None):
        with open(sidecar_path, "rb") as f:
            self.sidecar = tomllib.load(f)
        sc = self.sidecar
        self.name = sc["name"]
        if urdf_path is None:
            urdf_path = sc["urdf"]
            if not os.path.isabs(urdf_path):
                urdf_path = os.path.join(os.path.dirname(os.path.abspath(sidecar_path)), urdf_path)
        self.urdf_path = urdf_path
        self.model = pin.buildModelFromUrdf(urdf_path, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model

        self.sides = ("right", "left")
        self.leg_joints = []
        for side in self.sides:
            self.leg_joints += list(sc["legs"][side]["joints"])
        if len(self.leg_joints) != 12 or len(set(self.leg_joints)) != 12:
            raise SidecarError(f"need 12 distinct leg joints, got {self.leg_joints}")
        self.leg_joint_ids = []
        for name in self.leg_joints:
            if not m.existJointName(name):
                raise SidecarError(f"leg joint {name!r} is not a joint of {urdf_path}")
            jid = m.getJointId(name)
            if m.joints[jid].nv != 1:
                raise SidecarError(f"leg joint {name!r} is not a 1-DoF joint")
            self.leg_joint_ids.append(jid)
        # hip -> ankle, parent before child, one chain per leg
        for k in range(2):
            ids = self.leg_joint_ids[6 * k : 6 * k + 6]
            for a, b in zip(ids, ids[1:]):
                if m.parents[b] != a:
                    raise SidecarError(
                        f"{m.names[b]!r} does not follow {m.names[a]!r} directly in the URDF tree"
                    )
            if m.parents[ids[0]] != 1:
                raise SidecarError(f"{m.names[ids[0]]!r} is not attached to the floating base link")
        for side in self.sides:
            leg = sc["legs"][side]
            if leg["knee"] not in leg["joints"]:
                raise SidecarError(f"knee {leg['knee']!r} is not one of the {side} leg joints")
            if not m.existFrame(leg["sole_frame"]):
                raise SidecarError(f"sole frame {leg['sole_frame']!r} is not in the URDF")

        held = sc.get("held", {})
        self.held = dict(held)
        others = [m.names[j] for j in range(2, m.njoints) if j not in self.leg_joint_ids]
        missing = sorted(set(others) - set(held))
        extra = sorted(set(held) - set(others))
        if missing:
            raise SidecarError(f"non-fixed joints neither leg nor held: {missing}")
        if extra:
            raise SidecarError(f"held joints that are not non-fixed URDF joints: {extra}")
        for name, angle in held.items():
            jid = m.getJointId(name)
            iq = m.joints[jid].idx_q
            lo, hi = m.lowerPositionLimit[iq], m.upperPositionLimit[iq]
            if not (lo <= angle <= hi):
                raise SidecarError(f"held angle {name} = {angle} outside [{lo}, {hi}]")

        hm = sc["human_map"]
        if sorted(hm) != sorted(self.leg_joints):
            raise SidecarError("human_map must have exactly one entry per leg joint")
        for k, side in enumerate(self.sides):
            dofs = [hm[j]["human"] for j in self.leg_joints[6 * k : 6 * k + 6]]
            if sorted(dofs) != sorted(HUMAN_DOFS):
                raise SidecarError(f"{side} leg human_map must use each human DoF once, got {dofs}")

        self.sole_frames = [sc["legs"][s]["sole_frame"] for s in self.sides]
        # The floating base link: the body frame attached to the free flyer.
        base = [f.name for f in m.frames if f.parentJoint == 1 and f.type == pin.FrameType.BODY]
        if len(base) != 1:
            raise SidecarError(f"cannot tell the base link among {base}")
        self.base_frame = base[0]
        # The link the sole frame is fixed to (TORO r_foot, TALOS leg_right_6_link).
        self.foot_frames = []
        for s in self.sole_frames:
            jid = m.frames[m.getFrameId(s)].parentJoint
            body = [f.name for f in m.frames if f.parentJoint == jid and f.type == pin.FrameType.BODY]
            self.foot_frames.append(body[0])

        # velocity indices of the leg joints in pinocchio's v
        self.leg_iv = [m.joints[j].idx_v for j in self.leg_joint_ids]
        self.leg_iq = [m.joints[j].idx_q for j in self.leg_joint_ids]

    def leg_limits(self):
        m = self.model
        lo = np.array([m.lowerPositionLimit[i] for i in self.leg_iq])
        hi = np.array([m.upperPositionLimit[i] for i in self.leg_iq])
        return lo, hi

    def q_full(self, base_position, world_from_base, q_legs):
        """Pinocchio configuration from base pose (R body-to-world) and the 12 leg angles."""
        m = self.model
        q = pin.neutral(m)
        quat = pin.Quaternion(world_from_base)  # pinocchio stores x y z w
        q[0:3] = base_position
        q[3:7] = quat.coeffs()
        for name, angle in self.held.items():
            q[m.joints[m.getJointId(name)].idx_q] = angle
        for iq, a in zip(self.leg_iq, q_legs):
            q[iq] = a
        return q

    def to_ours(self, mat, world_from_base):
        """Columns of a matrix over pinocchio's v -> columns over our 18-vector
        [v_base_origin_world, omega_base_world, qdot_legs]: pinocchio's base
        velocity is [R^T v; R^T omega], so right-multiply the 6 base columns by
        blockdiag(R^T, R^T); keep only the leg columns, in sidecar order."""
        R = world_from_base
        out = np.zeros((mat.shape[0], 18))
        out[:, 0:3] = mat[:, 0:3] @ R.T
        out[:, 3:6] = mat[:, 3:6] @ R.T
        for k, iv in enumerate(self.leg_iv):
            out[:, 6 + k] = mat[:, iv]
        return out


def die(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(1)
