#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/seeds/<target>/.

Seeds are the repository's own scenes, meshes and textures (scene files from subdirectories get
their relative file names prefixed with that subdirectory, since the harness resolves names
against scenes/), plus small hand-made files covering format variants the repository lacks:
PLY in all three encodings, OBJ with negative indices, polygons and partial attributes, PNG in
every colour type and bit depth, uncompressed OpenEXR in half and float.

Run from the repository root: python3 fuzz/make_seeds.py
"""

import re
import struct
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"
OUT = ROOT / "fuzz" / "seeds"


def put(target, name, data):
    d = OUT / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def scene_seeds():
    for f in sorted(SCENES.rglob("*.xml")):
        rel = f.parent.relative_to(SCENES)
        if len(rel.parts) > 1:
            continue  # fragments that other scenes include, not scenes
        text = f.read_text()
        if str(rel) != ".":
            # value="x.obj" -> value="glass/x.obj" for names that are not absolute
            text = re.sub(
                r'(name="filename"\s+value=")(?!/)([^"]+)"',
                lambda m: f'{m.group(1)}{rel}/{m.group(2)}"',
                text,
            )
            text = re.sub(
                r'(<path\s+value=")(?!/)([^"]+)"',
                lambda m: f'{m.group(1)}{rel}/{m.group(2)}"',
                text,
            )
            text = re.sub(
                r'(<include\s+filename=")(?!/)([^"]+)"',
                lambda m: f'{m.group(1)}{rel}/{m.group(2)}"',
                text,
            )
        put("scene_xml", str(f.relative_to(SCENES)).replace("/", "_"), text)
    put(
        "scene_xml",
        "tiny.xml",
        '<scene version="3.0.0"><sensor type="perspective"/><shape type="sphere"/></scene>',
    )
    put(
        "scene_xml",
        "defaults.xml",
        """<scene version="3.0.0">
<default name="spp" value="4"/>
<integrator type="path"><integer name="max_depth" value="$spp"/></integrator>
<sensor type="perspective"><float name="fov" value="45"/>
<transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/>
<integer name="crop_offset_x" value="1"/><integer name="crop_width" value="3"/></film>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler></sensor>
<bsdf type="roughconductor" id="m"><float name="alpha" value="0.2"/></bsdf>
<shape type="rectangle"><ref id="m"/><transform name="to_world"><scale value="2"/>
<rotate x="1" angle="90"/><translate value="0 1 0"/></transform>
<emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
<shape type="ply"><string name="filename" value="meshes/quad.ply"/></shape>
<emitter type="constant"><spectrum name="radiance" value="400:1, 700:2"/></emitter>
</scene>""",
    )


def ply_seeds():
    for f in sorted((SCENES / "meshes").glob("*.ply")):
        put("ply", f.name, f.read_bytes())
    verts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    faces = [(0, 1, 2, 3)]

    def header(fmt, extra=""):
        return (
            f"ply\nformat {fmt} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            f"property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
            f"property float u\nproperty float v\n{extra}element face 1\n"
            "property list uchar int vertex_indices\nend_header\n"
        )

    body = "".join(f"{x} {y} {z} 0 0 1 {x} {y}\n" for x, y, z in verts)
    body += "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)
    put("ply", "ascii_nuv.ply", header("ascii") + body)
    for fmt, e in [("binary_little_endian", "<"), ("binary_big_endian", ">")]:
        data = header(fmt).encode()
        for x, y, z in verts:
            data += struct.pack(e + "8f", x, y, z, 0, 0, 1, x, y)
        for f in faces:
            data += struct.pack(e + "B", len(f)) + struct.pack(e + f"{len(f)}i", *f)
        put("ply", f"{fmt}.ply", data)
    # another element before the vertices, a double property and a ushort index list
    put(
        "ply",
        "extra_elements.ply",
        "ply\nformat ascii 1.0\ncomment x\nelement material 1\nproperty uchar red\n"
        "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
        "property uchar red\nelement face 1\nproperty list uchar ushort vertex_index\n"
        "end_header\n7\n0 0 0 1\n1 0 0 2\n0 1 0 3\n3 0 1 2\n",
    )


def obj_seeds():
    for f in sorted(SCENES.rglob("*.obj")):
        put("obj", f.name, f.read_bytes())
    put(
        "obj",
        "quad_all.obj",
        "mtllib x.mtl\no quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
        "vt 0 1\nvn 0 0 1\ng g1\nusemtl m\ns 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    put(
        "obj",
        "negative.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nf 1 2 4\nl 1 2\np 3\n",
    )
    put("obj", "vn_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n")
    put("obj", "comments.obj", "# comment\nv 0 0 0\nv 1 0 0\r\nv 0 1 0\n\nf 1 2 3\n")


def png_chunk(kind, data):
    return (
        struct.pack(">I", len(data))
        + kind
        + data
        + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    )


def png(w, h, bit_depth, colour_type, row_bytes, extra=b""):
    ihdr = struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 0)
    raw = b"".join(b"\x00" + row_bytes(y) for y in range(h))
    return (
        b"\x89PNG\r\n\x1a\n"
        + png_chunk(b"IHDR", ihdr)
        + extra
        + png_chunk(b"IDAT", zlib.compress(raw))
        + png_chunk(b"IEND", b"")
    )


def texture_seeds():
    for f in sorted(SCENES.rglob("*.png")) + sorted(SCENES.rglob("*.exr")):
        put("texture", f.name, f.read_bytes())
    w, h = 3, 2
    # (colour type, channels); bit depths 8 and 16
    for ct, ch in [(0, 1), (2, 3), (4, 2), (6, 4)]:
        for bd in (8, 16):
            n = bd // 8
            put(
                "texture",
                f"ct{ct}_{bd}.png",
                png(w, h, bd, ct, lambda y: bytes((x * 40 + y * 7 + i) % 256 for x in range(w * ch * n) for i in [0])),
            )
    plte = png_chunk(b"PLTE", bytes([255, 0, 0, 0, 255, 0, 0, 0, 255]))
    trns = png_chunk(b"tRNS", bytes([128]))
    put("texture", "palette.png", png(w, h, 8, 3, lambda y: bytes([0, 1, 2]), plte + trns))
    put("texture", "grey1.png", png(9, 2, 1, 0, lambda y: bytes([0b10101010, 0x80])))
    gama = png_chunk(b"gAMA", struct.pack(">I", 45455))
    put("texture", "gama.png", png(1, 1, 8, 2, lambda y: bytes([10, 20, 30]), gama))
    put("texture", "exr_half.exr", exr(2, 2, 1))
    put("texture", "exr_float.exr", exr(3, 1, 2))


def exr(w, h, pixel_type):
    """An uncompressed scanline OpenEXR with channels B, G, R (1 = half, 2 = float)."""

    def attr(name, kind, value):
        return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value

    chlist = b"".join(c + b"\0" + struct.pack("<iB3xii", pixel_type, 0, 1, 1) for c in [b"B", b"G", b"R"]) + b"\0"
    box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    head = (
        b"\x76\x2f\x31\x01"
        + struct.pack("<I", 2)
        + attr("channels", "chlist", chlist)
        + attr("compression", "compression", b"\0")
        + attr("dataWindow", "box2i", box)
        + attr("displayWindow", "box2i", box)
        + attr("lineOrder", "lineOrder", b"\0")
        + attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
        + attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0))
        + attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
        + b"\0"
    )
    fmt = "<e" if pixel_type == 1 else "<f"
    blocks = []
    for y in range(h):
        px = b"".join(struct.pack(fmt, 0.25 * (c + 1) + 0.1 * x + y) for c in range(3) for x in range(w))
        blocks.append(struct.pack("<ii", y, len(px)) + px)
    offset = len(head) + 8 * h
    table = b""
    for b in blocks:
        table += struct.pack("<Q", offset)
        offset += len(b)
    return head + table + b"".join(blocks)


if __name__ == "__main__":
    scene_seeds()
    ply_seeds()
    obj_seeds()
    texture_seeds()
