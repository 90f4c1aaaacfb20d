#!/usr/bin/env python3
"""Regenerate the small test meshes in this folder.

Run from anywhere: python3 scenes/meshes/make_meshes.py

All spheres are unit UV spheres (y up) with SEG segments around the axis and
RINGS bands from pole to pole; faces wind counter-clockwise seen from outside.
"""

import math
import os
import struct

SEG = 16
RINGS = 8
HERE = os.path.dirname(os.path.abspath(__file__))


def fmt(x):
    s = f"{x:.5f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def ring_point(i, j):
    theta = math.pi * i / RINGS
    phi = 2.0 * math.pi * j / SEG
    return (
        math.sin(theta) * math.cos(phi),
        math.cos(theta),
        -math.sin(theta) * math.sin(phi),
    )


def shared_sphere():
    """Positions shared between faces: two poles plus (RINGS-1)*SEG ring points.

    Returns (positions, polygons) where polygons are triangles at the poles and
    quads in between, as 0-based index lists.
    """
    pos = [(0.0, 1.0, 0.0)]
    for i in range(1, RINGS):
        for j in range(SEG):
            pos.append(ring_point(i, j))
    pos.append((0.0, -1.0, 0.0))
    bottom = len(pos) - 1

    def idx(i, j):
        return 1 + (i - 1) * SEG + (j % SEG)

    polys = []
    for j in range(SEG):
        polys.append([0, idx(1, j), idx(1, j + 1)])
    for i in range(1, RINGS - 1):
        for j in range(SEG):
            polys.append([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)])
    for j in range(SEG):
        polys.append([idx(RINGS - 1, j), bottom, idx(RINGS - 1, j + 1)])
    check_outward(pos, polys)
    return pos, polys


def check_outward(pos, polys):
    for p in polys:
        a, b, c = (pos[k] for k in p[:3])
        e1 = [b[t] - a[t] for t in range(3)]
        e2 = [c[t] - a[t] for t in range(3)]
        n = (
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        )
        centre = [sum(pos[k][t] for k in p) / len(p) for t in range(3)]
        assert sum(n[t] * centre[t] for t in range(3)) > 0.0, p


def fan(polys):
    tris = []
    for p in polys:
        for k in range(1, len(p) - 1):
            tris.append([p[0], p[k], p[k + 1]])
    return tris


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(data)


def sphere_smooth_obj():
    # Positions and normals are shared; texture coordinates form a
    # (RINGS+1) x (SEG+1) grid so that the seam and the poles get their own uvs.
    pos, _ = shared_sphere()
    bottom = len(pos) - 1

    def pidx(i, j):
        if i == 0:
            return 0
        if i == RINGS:
            return bottom
        return 1 + (i - 1) * SEG + (j % SEG)

    def tidx(i, j):
        return i * (SEG + 1) + j

    vts = []
    for i in range(RINGS + 1):
        for j in range(SEG + 1):
            # Pole texcoords sit half a segment over, one per pole triangle.
            u = (j + 0.5) / SEG if i in (0, RINGS) else j / SEG
            vts.append((u, 1.0 - i / RINGS))

    faces = []  # lists of (grid i, grid j)
    for j in range(SEG):
        faces.append([(0, j), (1, j), (1, j + 1)])
    for i in range(1, RINGS - 1):
        for j in range(SEG):
            faces.append([(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)])
    for j in range(SEG):
        faces.append([(RINGS - 1, j), (RINGS, j), (RINGS - 1, j + 1)])

    out = ["# unit UV sphere, %d x %d, with normals and texcoords" % (SEG, RINGS)]
    out.append("o sphere")
    out += ["v %s %s %s" % tuple(fmt(c) for c in p) for p in pos]
    out += ["vt %s %s" % tuple(fmt(c) for c in t) for t in vts]
    out += ["vn %s %s %s" % tuple(fmt(c) for c in p) for p in pos]
    for f in faces:
        refs = []
        for i, j in f:
            p = pidx(i, j) + 1
            refs.append("%d/%d/%d" % (p, tidx(i, j) + 1, p))
        out.append("f " + " ".join(refs))
    write("sphere_smooth.obj", "\n".join(out) + "\n")


def sphere_flat_obj():
    pos, polys = shared_sphere()
    out = ["# unit UV sphere, %d x %d, positions only, shared vertices" % (SEG, RINGS)]
    out += ["v %s %s %s" % tuple(fmt(c) for c in p) for p in pos]
    out += ["f " + " ".join(str(k + 1) for k in p) for p in polys]
    write("sphere_flat.obj", "\n".join(out) + "\n")


def sphere_smooth_ply():
    pos, polys = shared_sphere()
    tris = fan(polys)
    header = (
        "ply\n"
        "format binary_little_endian 1.0\n"
        "comment unit UV sphere, %d x %d, with normals\n"
        "element vertex %d\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "element face %d\n"
        "property list uchar uint vertex_indices\n"
        "end_header\n" % (SEG, RINGS, len(pos), len(tris))
    )
    body = b"".join(struct.pack("<6f", *p, *p) for p in pos)
    body += b"".join(struct.pack("<B3I", 3, *t) for t in tris)
    write("sphere_smooth.ply", header.encode("ascii") + body)


def sphere_nonormals_ply():
    pos, polys = shared_sphere()
    lines = [
        "ply",
        "format ascii 1.0",
        "comment unit UV sphere, %d x %d, no normals, quads and pole triangles" % (SEG, RINGS),
        "element vertex %d" % len(pos),
        "property double x",
        "property double y",
        "property double z",
        "property uchar red",
        "property uchar green",
        "property uchar blue",
        "element face %d" % len(polys),
        "property list uchar int vertex_index",
        "end_header",
    ]
    for p in pos:
        lines.append("%s %s %s 200 120 40" % tuple(fmt(c) for c in p))
    for p in polys:
        lines.append("%d %s" % (len(p), " ".join(str(k) for k in p)))
    write("sphere_nonormals.ply", "\n".join(lines) + "\n")


def quad_ply():
    lines = [
        "ply",
        "format ascii 1.0",
        "comment one unit quad in the z = 0 plane, facing +z",
        "element vertex 4",
        "property float x",
        "property float y",
        "property float z",
        "property float s",
        "property float t",
        "element face 1",
        "property list uchar int vertex_indices",
        "end_header",
        "-1 -1 0 0 0",
        "1 -1 0 1 0",
        "1 1 0 1 1",
        "-1 1 0 0 1",
        "4 0 1 2 3",
    ]
    write("quad.ply", "\n".join(lines) + "\n")


if __name__ == "__main__":
    sphere_smooth_obj()
    sphere_flat_obj()
    sphere_smooth_ply()
    sphere_nonormals_ply()
    quad_ply()
