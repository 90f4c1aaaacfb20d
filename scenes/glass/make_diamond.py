"""Writes diamond.obj: a simplified round brilliant cut (convex, 16-sided girdle), flat shaded.

Proportions of a Tolkowsky-like brilliant with girdle radius 1: table 57% of the diameter
(an octagon), crown angle 34.5 degrees, pavilion angle 40.75 degrees to a pointed culet, girdle
2% of the diameter thick. The crown has 8 star and 16 upper-girdle facets, the pavilion 16
facets. The stone is convex, so each triangle is wound to face away from the centroid.

    python3 scenes/glass/make_diamond.py      (writes scenes/glass/diamond.obj)
"""

import math
from pathlib import Path

GIRDLE = 16
TABLE = 8
R = 1.0
TABLE_R = 0.57
CROWN_H = (R - TABLE_R) * math.tan(math.radians(34.5))
PAVILION_D = R * math.tan(math.radians(40.75))
GIRDLE_HALF = 0.01


def ring(n, radius, y, phase):
    return [(radius * math.cos(phase + 2 * math.pi * k / n), y,
             radius * math.sin(phase + 2 * math.pi * k / n)) for k in range(n)]


def main():
    verts = []

    def add(points):
        base = len(verts)
        verts.extend(points)
        return list(range(base, base + len(points)))

    step = 2 * math.pi / GIRDLE
    top = add(ring(GIRDLE, R, GIRDLE_HALF, 0.0))        # girdle, upper edge
    bot = add(ring(GIRDLE, R, -GIRDLE_HALF, 0.0))       # girdle, lower edge
    # Table vertices sit above the odd girdle vertices (radially aligned).
    table = add(ring(TABLE, TABLE_R, GIRDLE_HALF + CROWN_H, step))
    culet = add([(0.0, -GIRDLE_HALF - PAVILION_D, 0.0)])[0]
    table_c = add([(0.0, GIRDLE_HALF + CROWN_H, 0.0)])[0]

    tris = []
    for k in range(TABLE):
        t0, t1 = table[k], table[(k + 1) % TABLE]
        j = 2 * k + 1
        g_prev, g, g_next = top[j - 1], top[j], top[(j + 1) % GIRDLE]
        tris += [(g_prev, g, t0), (g, g_next, t0), (t0, g_next, t1)]  # upper girdle, star
        tris.append((table_c, t0, t1))                                # table
    for j in range(GIRDLE):
        a, b = j, (j + 1) % GIRDLE
        tris += [(top[a], bot[a], bot[b]), (top[a], bot[b], top[b])]  # girdle band
        tris.append((bot[a], culet, bot[b]))                          # pavilion

    cx = sum(v[0] for v in verts) / len(verts)
    cy = sum(v[1] for v in verts) / len(verts)
    cz = sum(v[2] for v in verts) / len(verts)
    out = ["# simplified round brilliant, written by make_diamond.py", f"# {len(tris)} facets"]
    out += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    for t in tris:
        p = [verts[i] for i in t]
        e1 = [p[1][i] - p[0][i] for i in range(3)]
        e2 = [p[2][i] - p[0][i] for i in range(3)]
        n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        c = [sum(q[i] for q in p) / 3 for i in range(3)]
        outward = n[0] * (c[0] - cx) + n[1] * (c[1] - cy) + n[2] * (c[2] - cz)
        if outward < 0:
            t = (t[0], t[2], t[1])
        out.append("f " + " ".join(str(i + 1) for i in t))
    Path(__file__).with_name("diamond.obj").write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
