"""Writes python/kinoretime/data/kino4.urdf: the bundled HRP-4-sized humanoid.

Sources of each figure (also in the URDF's header comment):
- Overall size: HRP-4 (Kaneko et al., "Humanoid robot HRP-4", IROS 2011): 1.51 m tall, 39 kg.
- Segment masses (fractions of body mass), centre-of-mass locations and radii of gyration
  (fractions of segment length): Winter, "Biomechanics and Motor Control of Human Movement",
  4th ed., Table 4.1 (after Dempster), scaled to 39 kg and 1.51 m. Segment lengths: the same
  table's fractions of height H. The trunk (0.497 M) is split into pelvis (0.142) and
  thorax-abdomen (0.355) as in that table.
- Inertias: Winter's radius of gyration about the transverse axes; about the long axis a
  solid cylinder of the segment's width (not in the table; an assumption).
- Joint layout: HRP-4's leg (hip yaw-roll-pitch, knee, ankle pitch-roll), 2-DoF waist and neck,
  7-DoF arms, one gripper joint per hand: 32 DoF. Hips 9 cm from the midline (robot-like; a
  human pelvis would be wider).
- Soles: 22 cm x 12 cm rectangles (HRP-4-like), the ankle 7 cm above the sole.
- Effort and velocity limits: HRP-4's are not published; the figures are assumptions typical of
  harmonic-drive humanoids of this size (legs 50-200 N·m, 6 rad/s; arms 10-40 N·m, 5 rad/s).
  At 50 % (the paper's P1) the stance knee needs about 160 N·m of peak limit in the crouched
  single support of this motion.
"""

import pathlib

H, M = 1.51, 39.0
OUT = pathlib.Path(__file__).resolve().parents[1] / "python" / "kinoretime" / "data" / "kino4.urdf"

# Winter Table 4.1: mass fraction, COM from proximal end (fraction of length), radius of
# gyration about the COM (fraction of length), length (fraction of H), width (m, for the long axis).
SEGMENTS = {
    "pelvis": (0.142, 0.5, 0.40, 0.10, 0.24),
    "torso": (0.355, 0.5, 0.40, 0.288 - 0.10, 0.26),
    "head": (0.081, 0.5, 0.495, 0.13, 0.16),
    "upper_arm": (0.028, 0.436, 0.322, 0.186, 0.08),
    "forearm": (0.016, 0.430, 0.303, 0.146, 0.07),
    "hand": (0.006, 0.506, 0.297, 0.108, 0.06),
    "thigh": (0.100, 0.433, 0.323, 0.245, 0.12),
    "shank": (0.0465, 0.433, 0.302, 0.246, 0.09),
    "foot": (0.0145, 0.5, 0.475, 0.152, 0.08),
}
ANKLE_HEIGHT = 0.07
SOLE = (-0.08, 0.14, 0.06)  # x from, x to, half width


def inertial(segment, axis="z", down=True):
    """Mass, COM and inertia of a segment whose long axis is `axis` (from its proximal joint,
    pointing down if `down`)."""
    frac, com, gyr, length_frac, width = SEGMENTS[segment]
    m = frac * M
    length = length_frac * H if segment not in ("foot",) else length_frac * H
    c = com * length * (-1 if down else 1)
    transverse = m * (gyr * length) ** 2
    longitudinal = 0.5 * m * (width / 2) ** 2
    ixx = iyy = izz = transverse
    xyz = [0.0, 0.0, 0.0]
    if axis == "z":
        izz = longitudinal
        xyz[2] = c
    elif axis == "x":
        ixx = longitudinal
        xyz[0] = c
    return (
        f'    <inertial><origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/>'
        f'<mass value="{m:.5f}"/>\n'
        f'      <inertia ixx="{ixx:.6f}" ixy="0" ixz="0"'
        f' iyy="{iyy:.6f}" iyz="0" izz="{izz:.6f}"/></inertial>\n'
    )


def length(segment):
    return SEGMENTS[segment][3] * H


links, joints = [], []


def link(name, body=""):
    links.append(f'  <link name="{name}">\n{body}  </link>\n')


def joint(name, parent, child, xyz, axis, lower, upper, effort, velocity, kind="revolute"):
    joints.append(
        f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>\n'
        f'    <origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/><axis xyz="{axis}"/>\n'
        f'    <limit lower="{lower:.4f}" upper="{upper:.4f}"'
        f' effort="{effort}" velocity="{velocity}"/></joint>\n'
    )


def fixed(name, parent, child, xyz):
    joints.append(
        f'  <joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>\n'
        f'    <origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/></joint>\n'
    )


hip_height = length("thigh") + length("shank") + ANKLE_HEIGHT
link("base_link", inertial("pelvis", down=False))
# Waist and torso.
link("waist_link")
joint("WAIST_P", "base_link", "waist_link", (0, 0, length("pelvis")), "0 1 0", -0.5, 1.0, 80, 4)
link("torso_link", inertial("torso", down=False))
joint("WAIST_Y", "waist_link", "torso_link", (0, 0, 0), "0 0 1", -1.0, 1.0, 80, 4)
shoulder_z = length("torso")
link("neck_link")
joint("NECK_Y", "torso_link", "neck_link", (0, 0, shoulder_z + 0.03), "0 0 1", -1.0, 1.0, 10, 4)
link("head_link", inertial("head", down=False))
joint("NECK_P", "neck_link", "head_link", (0, 0, 0), "0 1 0", -0.5, 0.8, 10, 4)
for side, sign in (("L", 1), ("R", -1)):
    # Arm: shoulder pitch-roll-yaw, elbow, wrist yaw-pitch-roll, gripper.
    p = f"{side}_"
    link(p + "shoulder_p_link")
    joint(
        p + "SHOULDER_P",
        "torso_link",
        p + "shoulder_p_link",
        (0, sign * 0.195, shoulder_z),
        "0 1 0",
        -3.0,
        1.5,
        40,
        5,
    )
    link(p + "shoulder_r_link")
    lo, hi = (-0.2, 1.6) if sign > 0 else (-1.6, 0.2)
    joint(
        p + "SHOULDER_R",
        p + "shoulder_p_link",
        p + "shoulder_r_link",
        (0, 0, 0),
        "1 0 0",
        lo,
        hi,
        40,
        5,
    )
    link(p + "upper_arm_link", inertial("upper_arm"))
    joint(
        p + "SHOULDER_Y",
        p + "shoulder_r_link",
        p + "upper_arm_link",
        (0, 0, 0),
        "0 0 1",
        -1.5,
        1.5,
        20,
        5,
    )
    link(p + "forearm_link", inertial("forearm"))
    joint(
        p + "ELBOW_P",
        p + "upper_arm_link",
        p + "forearm_link",
        (0, 0, -length("upper_arm")),
        "0 1 0",
        -2.3,
        0.0,
        30,
        5,
    )
    link(p + "wrist_y_link")
    joint(
        p + "WRIST_Y",
        p + "forearm_link",
        p + "wrist_y_link",
        (0, 0, -length("forearm")),
        "0 0 1",
        -1.5,
        1.5,
        10,
        6,
    )
    link(p + "wrist_p_link")
    joint(
        p + "WRIST_P", p + "wrist_y_link", p + "wrist_p_link", (0, 0, 0), "0 1 0", -1.2, 1.2, 10, 6
    )
    link(p + "hand_link", inertial("hand"))
    joint(p + "WRIST_R", p + "wrist_p_link", p + "hand_link", (0, 0, 0), "1 0 0", -1.2, 1.2, 10, 6)
    link(
        p + "gripper_link",
        '    <inertial><origin xyz="0 0 -0.04"/><mass value="0.05"/>\n'
        '      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="1e-5"/></inertial>\n',
    )
    joint(p + "HAND", p + "hand_link", p + "gripper_link", (0, 0, -0.06), "0 1 0", 0.0, 1.0, 5, 2)
    # Leg: hip yaw-roll-pitch, knee, ankle pitch-roll, sole frame.
    link(p + "hip_y_link")
    joint(
        p + "HIP_Y", "base_link", p + "hip_y_link", (0, sign * 0.09, 0), "0 0 1", -0.8, 0.8, 50, 6
    )
    link(p + "hip_r_link")
    joint(p + "HIP_R", p + "hip_y_link", p + "hip_r_link", (0, 0, 0), "1 0 0", -0.8, 0.8, 100, 6)
    link(p + "thigh_link", inertial("thigh"))
    joint(p + "HIP_P", p + "hip_r_link", p + "thigh_link", (0, 0, 0), "0 1 0", -2.0, 0.6, 200, 6)
    link(p + "shank_link", inertial("shank"))
    joint(
        p + "KNEE_P",
        p + "thigh_link",
        p + "shank_link",
        (0, 0, -length("thigh")),
        "0 1 0",
        0.0,
        2.4,
        200,
        6,
    )
    link(p + "ankle_p_link")
    joint(
        p + "ANKLE_P",
        p + "shank_link",
        p + "ankle_p_link",
        (0, 0, -length("shank")),
        "0 1 0",
        -1.0,
        0.8,
        120,
        6,
    )
    foot = inertial("foot", axis="x", down=False).replace('xyz="0.07', 'xyz="0.03')
    foot = foot.replace('<origin xyz="', '<origin xyz="').replace(
        ' 0.00000"/><mass', f' {-ANKLE_HEIGHT / 2:.5f}"/><mass'
    )
    link(p + "foot_link", foot)
    joint(p + "ANKLE_R", p + "ankle_p_link", p + "foot_link", (0, 0, 0), "1 0 0", -0.6, 0.6, 60, 6)
    link(p + "sole_link")
    fixed(p + "SOLE", p + "foot_link", p + "sole_link", (0, 0, -ANKLE_HEIGHT))

header = __doc__.replace("--", "- ")
OUT.write_text(
    '<?xml version="1.0"?>\n<!-- kino4: an HRP-4-sized humanoid bundled with kinoretime.'
    " Generated by tools/make_kino4.py.\n"
    + header
    + f"Hip height at full extension: {hip_height:.3f} m."
    f" Sole corners in the sole frames: x in [{SOLE[0]}, {SOLE[1]}],"
    f" y in [-{SOLE[2]}, {SOLE[2]}].\n-->\n"
    + '<robot name="kino4">\n'
    + "".join(links)
    + "".join(joints)
    + "</robot>\n"
)
print(f"wrote {OUT}: {len([j for j in joints if 'revolute' in j])} joints, {M} kg")
