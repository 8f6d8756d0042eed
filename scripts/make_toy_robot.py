#!/usr/bin/python3
"""Writes tests/fixtures/toy_robot/: a small two-armed robot (URDF, z up, its
base link on the floor) with two STL meshes of its own, for the tests that
render a user's URDF without ../shared.

  /usr/bin/python3 scripts/make_toy_robot.py [OUT_DIR]

The robot: an octagonal pedestal column (mesh, 0.7 m), a box torso, a sphere
head with a box screen, and two arms of three revolute joints (shoulder
pitch, shoulder roll, elbow) hanging down at zero, each upper arm a tapered
mesh, each forearm a cylinder, a small box hand at the tip.
"""
import math
import os
import struct
import sys


def write_stl(path, tris):
    with open(path, "wb") as f:
        f.write(b"robodance toy robot fixture (scripts/make_toy_robot.py)".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for a, b, c in tris:
            u = [b[i] - a[i] for i in range(3)]
            v = [c[i] - a[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            ln = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(struct.pack("<3f", *[x / ln for x in n]))
            for p in (a, b, c):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def prism(sides, r_bottom, r_top, z0, z1):
    """A closed prism (frustum) along z, outward-facing triangles."""
    ring = lambda r, z: [(r * math.cos(2 * math.pi * k / sides), r * math.sin(2 * math.pi * k / sides), z)
                         for k in range(sides)]
    lo, hi = ring(r_bottom, z0), ring(r_top, z1)
    tris = []
    for k in range(sides):
        j = (k + 1) % sides
        tris.append((lo[k], lo[j], hi[j]))
        tris.append((lo[k], hi[j], hi[k]))
        tris.append(((0, 0, z0), lo[j], lo[k]))
        tris.append(((0, 0, z1), hi[k], hi[j]))
    return tris


URDF = """<?xml version="1.0"?>
<!-- A toy two-armed robot for robodance's tests (scripts/make_toy_robot.py). -->
<robot name="toy">
  <material name="blue"><color rgba="0.15 0.3 0.7 1"/></material>
  <material name="grey"><color rgba="0.5 0.5 0.52 1"/></material>
  <link name="base">
    <visual><geometry><mesh filename="package://toy_robot/meshes/pedestal.stl"/></geometry>
      <material name="grey"/></visual>
  </link>
  <link name="torso">
    <visual><origin xyz="0 0 0.25"/><geometry><box size="0.25 0.4 0.5"/></geometry>
      <material name="blue"/></visual>
  </link>
  <joint name="torso_fixed" type="fixed"><parent link="base"/><child link="torso"/><origin xyz="0 0 0.7"/></joint>
  <link name="head">
    <visual><geometry><sphere radius="0.11"/></geometry><material name="grey"/></visual>
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.02 0.14 0.1"/></geometry>
      <material name="screen"><color rgba="0.9 0.8 0.3 1"/></material></visual>
  </link>
  <joint name="neck" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.63"/></joint>
{arms}
</robot>
"""

ARM = """  <link name="{s}_shoulder">
    <visual><geometry><sphere radius="0.06"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="{s}_shoulder_pitch" type="revolute"><parent link="torso"/><child link="{s}_shoulder"/>
    <origin xyz="0 {y} 0.45"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="1.5" effort="50"/></joint>
  <link name="{s}_upper_arm">
    <visual><geometry><mesh filename="../meshes/upper_arm.stl"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="{s}_shoulder_roll" type="revolute"><parent link="{s}_shoulder"/><child link="{s}_upper_arm"/>
    <origin xyz="0 {y2} 0"/><axis xyz="1 0 0"/><limit lower="-1.5" upper="1.5" velocity="1.5" effort="50"/></joint>
  <link name="{s}_forearm">
    <visual><origin xyz="0 0 -0.14"/><geometry><cylinder radius="0.04" length="0.28"/></geometry>
      <material name="grey"/></visual>
  </link>
  <joint name="{s}_elbow" type="revolute"><parent link="{s}_upper_arm"/><child link="{s}_forearm"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2.0" upper="0.2" velocity="1.5" effort="30"/></joint>
  <link name="{s}_hand">
    <visual><geometry><box size="0.06 0.03 0.08"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="{s}_wrist_fixed" type="fixed"><parent link="{s}_forearm"/><child link="{s}_hand"/>
    <origin xyz="0 0 -0.3"/></joint>"""


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "tests", "fixtures",
                                                             "toy_robot")
    os.makedirs(os.path.join(out, "meshes"), exist_ok=True)
    os.makedirs(os.path.join(out, "urdf"), exist_ok=True)
    # The pedestal: a column on a wider foot, base frame at the floor.
    write_stl(os.path.join(out, "meshes", "pedestal.stl"), prism(8, 0.3, 0.26, 0.0, 0.06) + prism(8, 0.09, 0.09, 0.06, 0.7))
    # The upper arm: 0.3 m down from the shoulder, narrowing to the elbow.
    write_stl(os.path.join(out, "meshes", "upper_arm.stl"), prism(8, 0.04, 0.055, -0.3, 0.0))
    arms = "\n".join(ARM.format(s=s, y=y, y2=y2) for s, y, y2 in (("left", 0.24, 0.05), ("right", -0.24, -0.05)))
    with open(os.path.join(out, "urdf", "toy.urdf"), "w") as f:
        f.write(URDF.replace("{arms}", arms))
    with open(os.path.join(out, "package.xml"), "w") as f:
        f.write('<?xml version="1.0"?>\n<package format="2"><name>toy_robot</name><version>0.0.1</version>'
                '<description>robodance test fixture</description><maintainer email="x@y.z">robodance</maintainer>'
                '<license>as robodance</license></package>\n')
    with open(os.path.join(out, "poses.txt"), "w") as f:
        f.write("# Poses of the toy robot (scripts/make_toy_robot.py): left pitch roll elbow, right pitch roll elbow\n"
                "hang: 0 0 0  0 0 0\n"
                "wave_left: -2.2 0.6 -0.8  0 0 0\n"
                "wave_right: 0 0 0  -2.2 -0.6 -0.8\n"
                "arms_out: 0 1.4 0  0 -1.4 0\n"
                "forward: -1.5 0 -0.3  -1.5 0 -0.3\n")


if __name__ == "__main__":
    main()
