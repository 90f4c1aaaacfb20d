#!/usr/bin/env python3
"""A scene of many instances of one large mesh, to measure what instancing costs.

    python3 validation/make_instances.py OUT_DIR --triangles 1000000 --instances 10000

writes OUT_DIR/bumps.ply (a bumpy square sheet of about TRIANGLES triangles, binary PLY) and
OUT_DIR/instances.xml: a shapegroup holding the sheet, placed INSTANCES times on a grid, under
a constant environment, seen from above. Nothing here is committed output: run it, then e.g.

    /usr/bin/time -v luz render OUT_DIR/instances.xml --spp 4 -o OUT_DIR/instances.exr

and read "Maximum resident set size". Pure Python (no NumPy), so it runs on a bare machine.
"""

import argparse
import array
import math
import os
import sys


def write_sheet(path, triangles):
    n = max(1, int(math.sqrt(triangles / 2)))
    verts = array.array("f")
    for j in range(n + 1):
        for i in range(n + 1):
            x, z = 2 * i / n - 1, 2 * j / n - 1
            y = 0.05 * math.sin(12 * x) * math.cos(12 * z)
            verts.extend((x, y, z))
    faces = bytearray()
    row = array.array("i", [0, 0, 0])
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            for tri in ((a, a + n + 1, a + 1), (a + 1, a + n + 1, a + n + 2)):
                row[0], row[1], row[2] = tri
                faces.append(3)
                faces.extend(row.tobytes())
    if sys.byteorder != "little":
        verts.byteswap()
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {(n + 1) ** 2}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {2 * n * n}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(verts.tobytes())
        f.write(faces)
    return 2 * n * n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--instances", type=int, default=10_000)
    ap.add_argument("--size", type=int, default=256, help="film width and height")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    tris = write_sheet(os.path.join(a.out, "bumps.ply"), a.triangles)
    side = math.ceil(math.sqrt(a.instances))
    placed = []
    for k in range(a.instances):
        x, z = (k % side - side / 2) * 2.2, (k // side - side / 2) * 2.2
        placed.append(
            f'    <shape type="instance"><ref id="sheet"/><transform name="to_world">'
            f'<rotate y="1" angle="{(37 * k) % 360}"/><translate x="{x:.3f}" z="{z:.3f}"/>'
            f"</transform></shape>"
        )
    extent = side * 2.2
    xml = f"""<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, {1.6 * extent:.2f}, {0.4 * extent:.2f}" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="{a.size}"/><integer name="height" value="{a.size}"/></film>
    </sensor>
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
    <shape type="shapegroup" id="sheet">
        <shape type="ply"><string name="filename" value="bumps.ply"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.5, 0.4"/></bsdf></shape>
    </shape>
{chr(10).join(placed)}
</scene>
"""
    with open(os.path.join(a.out, "instances.xml"), "w") as f:
        f.write(xml)
    print(f"{a.out}/instances.xml: {a.instances} instances of {tris} triangles "
          f"({a.instances * tris:.3g} triangles placed)")


if __name__ == "__main__":
    main()
