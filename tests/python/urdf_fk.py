"""An independent forward kinematics of a chain URDF, for checking where a robot description puts
its <visual> and <collision> elements (tests/python/test_foxglove.py, tests/zoo/test_drawn_arms.py):
each joint is origin(xyz, rpy) · rotation about its axis (revolute, continuous) or translation
along it (prismatic), composed from the root; rpy is URDF's fixed-axis roll-pitch-yaw,
R = Rz(yaw)·Ry(pitch)·Rx(roll). Mimic joints are not followed: give their values in q.
"""

import xml.etree.ElementTree as ET

import numpy as np


def rpy_matrix(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def origin(el):
    o = el.find("origin")
    xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rpy_matrix(rpy), xyz
    return T


def axis_angle(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return T


def urdf_shapes(text, q):
    """World pose, tag and geometry of every <visual>/<collision> of a chain URDF at joint values q
    {name: value}: an independent URDF FK (origin · rotation about the axis, joint by joint)."""
    root = ET.fromstring(text)
    joints = {j.find("child").get("link"): j for j in root.iter("joint")}
    cache = {}

    def pose(link):
        if link not in cache:
            j = joints.get(link)
            if j is None:
                cache[link] = np.eye(4)
            else:
                T = pose(j.find("parent").get("link")) @ origin(j)
                axis = [float(v) for v in (j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0").split()]
                value = q.get(j.get("name"), 0.0)
                if j.get("type") in ("revolute", "continuous"):
                    T = T @ axis_angle(axis, value)
                elif j.get("type") == "prismatic":
                    shift = np.eye(4)
                    shift[:3, 3] = np.asarray(axis, float) / np.linalg.norm(axis) * value
                    T = T @ shift
                cache[link] = T
        return cache[link]

    out = []
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                g = el.find("geometry")[0]
                color = el.find("material/color")
                out.append({"tag": tag, "link": link.get("name"), "pose": pose(link.get("name")) @ origin(el), "kind": g.tag,
                            "attrs": dict(g.attrib), "color": color.get("rgba") if color is not None else None})
    return out
