"""How luz scales with mesh size: load, BVH build, peak memory and ray throughput (issue 14).

Usage (from the repository root, after `cargo build --release -p luz-cli`):
    validation/.venv/bin/python validation/scale.py [--sizes 1e3,1e4,1e5,1e6,1e7] \
        [--formats ply,obj] [--repeats 3] [--spp 16] [--no-mitsuba] [--keep DIR] \
        [--out validation/report/scale]

A bumpy sphere (a UV sphere of 4m² triangles, radially displaced by smooth bumps) of
about N triangles is written as binary PLY and as OBJ into a temporary directory (not kept
unless --keep), and placed in the Cornell room (scenes/cornell-box.xml without its two boxes).
For each N and format:

  * load runs (--repeats of them; one at N >= 1e7): `luz render` of a 16x16 film at 1 spp, under
    `/usr/bin/time -v`, so that the process is nearly all load. From luz's summary line: the load
    time and the part of it that built the scene's BVH ("load X s, BVH Y s"); from time -v: the
    peak RSS ("Maximum resident set size"), bytes per triangle = peak RSS / triangles, and the
    CPU utilisation of the run, (user + sys) / wall, in cores;
  * a render run (PLY only; rays/s do not depend on the file format): 256x256 at --spp, Mrays/s
    from the summary line, and its peak RSS;
  * Mitsuba 3 (llvm_ad_rgb) `mi.load_file` of the same PLY scene, in a fresh process per repeat
    (wall seconds of load_file alone, which includes Mitsuba's own BVH build).

The bare room with the Cornell box's two boxes (scenes/cornell-box.xml) is rendered the same way
for the rays/s baseline. Medians over the repeats are reported with the 1-minute load average
seen during the runs (the machine is shared: wall times are noisy, CPU utilisation tells how many
cores the run actually got). Output: OUT.md (markdown table) and OUT.json (every run).
"""

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
LUZ = Path(os.environ.get("LUZ", REPO / "target" / "release" / "luz"))  # LUZ=... to time another build
LLVM = "/lib/x86_64-linux-gnu/libLLVM.so.19.1"

SUMMARY = re.compile(
    r" in (?P<wall>[\d.]+) s \(load (?P<load>[\d.]+) s, BVH (?P<bvh>[\d.]+) s\): "
    r"(?P<msps>[\d.]+) Msamples/s, (?P<mrays>[\d.]+) Mrays/s")


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1e3,1e4,1e5,1e6,1e7", help="triangle counts (comma-separated)")
    ap.add_argument("--formats", default="ply,obj", help="mesh formats: ply, obj (default both)")
    ap.add_argument("--repeats", type=int, default=3, help="load runs per size and format (1 at >= 1e7)")
    ap.add_argument("--spp", type=int, default=16, help="spp of the 256x256 render runs (default 16)")
    ap.add_argument("--no-mitsuba", action="store_true", help="skip the Mitsuba load timings")
    ap.add_argument("--keep", help="write the meshes and scenes here and keep them")
    ap.add_argument("--out", default=str(REPO / "validation" / "report" / "scale"),
                    help="output path without extension (default validation/report/scale)")
    ap.add_argument("--label", default="", help="a note for the report header (e.g. the commit)")
    args = ap.parse_args(argv)
    args.sizes = [int(float(s)) for s in args.sizes.split(",")]
    args.formats = args.formats.split(",")
    if args.repeats < 1 or args.spp < 1 or any(n < 8 for n in args.sizes):
        ap.error("--repeats and --spp must be positive and sizes at least 8")
    if not set(args.formats) <= {"ply", "obj"}:
        ap.error("--formats takes ply and/or obj")
    return args


def bumpy_sphere(n_tris):
    """Vertices (V,3) float32 and triangles (T,3) int32 of a displaced UV sphere of about
    n_tris triangles: m rings of 2m vertices between the poles, so 2·2m triangles in the two
    polar caps and 2·2m·(m − 1) between the rings, 4m² in all."""
    m = max(2, round(math.sqrt(n_tris / 4)))
    nu, rings = 2 * m, m
    theta = np.pi * np.arange(1, rings + 1) / (rings + 1)  # polar angle of each ring
    phi = 2 * np.pi * np.arange(nu) / nu
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    # Smooth bumps: a few octaves of products of sines, amplitude 4% of the radius.
    bump = (0.025 * np.sin(7 * th) * np.sin(6 * ph) + 0.015 * np.sin(23 * th + 1) * np.sin(19 * ph)
            + 0.008 * np.sin(61 * th) * np.cos(57 * ph + 2))
    r = 1.0 + bump
    ring_pts = np.stack([r * np.sin(th) * np.cos(ph), r * np.cos(th), r * np.sin(th) * np.sin(ph)], -1)
    verts = np.concatenate([[[0.0, 1.0, 0.0]], ring_pts.reshape(-1, 3), [[0.0, -1.0, 0.0]]]).astype(np.float32)
    north, south = 0, 1 + rings * nu
    idx = lambda j, i: 1 + j * nu + (i % nu)  # noqa: E731 (vertex of ring j, longitude i)
    i = np.arange(nu)
    tris = [np.stack([np.full(nu, north), idx(0, i + 1), idx(0, i)], -1)]
    j, i = np.meshgrid(np.arange(rings - 1), np.arange(nu), indexing="ij")
    j, i = j.ravel(), i.ravel()
    a, b, c, d = idx(j, i), idx(j, i + 1), idx(j + 1, i), idx(j + 1, i + 1)
    tris.append(np.stack([a, b, d], -1))
    tris.append(np.stack([a, d, c], -1))
    tris.append(np.stack([np.full(nu, south), idx(rings - 1, i[:nu]), idx(rings - 1, i[:nu] + 1)], -1))
    return verts, np.concatenate(tris).astype(np.int32)


def write_ply(path, verts, tris):
    """Binary little-endian PLY: float x y z, uchar-counted int vertex_indices."""
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n")
    faces = np.zeros(len(tris), dtype=[("n", "u1"), ("i", "<i4", 3)])
    faces["n"], faces["i"] = 3, tris
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(verts.astype("<f4").tobytes())
        f.write(faces.tobytes())


def write_obj(path, verts, tris):
    """Plain OBJ (v and f lines, 1-based indices), written in chunks to bound memory."""
    with open(path, "w") as f:
        for k in range(0, len(verts), 1 << 20):
            v = verts[k:k + (1 << 20)]
            f.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in v.tolist()))
        for k in range(0, len(tris), 1 << 20):
            t = tris[k:k + (1 << 20)] + 1
            f.write("".join(f"f {a} {b} {c}\n" for a, b, c in t.tolist()))


def room_scene(mesh_xml, boxes):
    """The Cornell room of scenes/cornell-box.xml with `mesh_xml` in place of its two boxes
    (or with them, for `boxes`); film size $res, spp $spp."""
    text = (REPO / "scenes" / "cornell-box.xml").read_text()
    text = text.replace('<default name="spp" value="64"/>',
                        '<default name="spp" value="64"/>\n    <default name="res" value="256"/>')
    text = re.sub(r'(<integer name="(width|height)" value=")256(")', r"\g<1>$res\g<3>", text)
    if not boxes:
        text = re.sub(r'\s*<shape type="cube" id="(small|large)-box">.*?</shape>', "", text, flags=re.S)
        text = text.replace("</scene>", mesh_xml + "\n</scene>")
    return text


def mesh_shape(kind, path):
    return (f'    <shape type="{kind}" id="bumpy">\n        <string name="filename" value="{path}"/>\n'
            '        <transform name="to_world">\n            <scale value="0.45"/>\n'
            '            <translate x="0" y="-0.5" z="0"/>\n        </transform>\n'
            '        <ref id="white"/>\n    </shape>')


def loadavg():
    return os.getloadavg()[0]


def time_v(cmd, env=None):
    """Runs cmd under /usr/bin/time -v; returns (stdout, wall s, cpu s, peak RSS bytes)."""
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{p.stderr[-2000:]}")
    field = lambda name: re.search(rf"{re.escape(name)}: (.*)", p.stderr).group(1)  # noqa: E731
    wall_txt = field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")
    wall = sum(float(x) * 60 ** k for k, x in enumerate(reversed(wall_txt)))
    cpu = float(field("User time (seconds)")) + float(field("System time (seconds)"))
    rss = int(field("Maximum resident set size (kbytes)")) * 1024
    return p.stdout, wall, cpu, rss


def luz_run(scene, res, spp, out_dir):
    out, wall, cpu, rss = time_v([str(LUZ), "render", str(scene), "-D", f"res={res}", "--spp", str(spp),
                                  "-q", "-o", str(out_dir / "out.exr")])
    m = SUMMARY.search(out)
    if not m:
        raise RuntimeError(f"no summary line in luz's output: {out!r}")
    return {"load_s": float(m["load"]), "bvh_s": float(m["bvh"]), "render_s": float(m["wall"]),
            "mrays_s": float(m["mrays"]), "wall_s": wall, "cpu_s": cpu, "cores": cpu / max(wall, 1e-9),
            "peak_rss": rss, "loadavg": loadavg()}


MITSUBA_LOAD = """
import os, sys, time, json
import mitsuba as mi
mi.set_variant("llvm_ad_rgb")
t0 = time.perf_counter()
scene = mi.load_file(sys.argv[1], res=16)
print(json.dumps({"load_s": time.perf_counter() - t0}))
"""


def mitsuba_run(scene):
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=os.environ.get("DRJIT_LIBLLVM_PATH", LLVM))
    out, wall, cpu, rss = time_v([sys.executable, "-c", MITSUBA_LOAD, str(scene)], env=env)
    r = json.loads(out.strip().splitlines()[-1])
    r.update(peak_rss=rss, loadavg=loadavg())
    return r


def has_mitsuba():
    """Whether this Python (validation/.venv's) can import Mitsuba 3."""
    try:
        import mitsuba  # noqa: F401
    except ImportError:
        print("note: no mitsuba in this Python; Mitsuba load times are skipped", flush=True)
        return False
    return True


def med(runs, key):
    return statistics.median(r[key] for r in runs)


def main(argv):
    args = parse_args(argv)
    if not LUZ.exists():
        sys.exit(f"{LUZ} is missing: cargo build --release -p luz-cli")
    mitsuba = not args.no_mitsuba and has_mitsuba()
    tmp_ctx = None if args.keep else tempfile.TemporaryDirectory(prefix="luz-scale-")
    work = Path(args.keep or tmp_ctx.name)
    work.mkdir(parents=True, exist_ok=True)
    results = {"label": args.label, "spp": args.spp, "cpus": os.cpu_count(), "sizes": []}

    bare = work / "bare.xml"
    bare.write_text(room_scene("", boxes=True))
    base = [luz_run(bare, 256, args.spp, work) for _ in range(args.repeats)]
    results["bare_mrays_s"] = med(base, "mrays_s")
    print(f"bare Cornell box: {results['bare_mrays_s']:.2f} Mrays/s", flush=True)

    for n in args.sizes:
        verts, tris = bumpy_sphere(n)
        reps = 1 if n >= 10_000_000 else args.repeats
        entry = {"target": n, "triangles": int(len(tris)), "vertices": int(len(verts)), "formats": {}}
        t0 = time.perf_counter()
        for fmt in args.formats:
            mesh = work / f"bumpy-{n}.{fmt}"
            (write_ply if fmt == "ply" else write_obj)(mesh, verts, tris)
            scene = work / f"bumpy-{n}-{fmt}.xml"
            scene.write_text(room_scene(mesh_shape(fmt, mesh), boxes=False))
            entry["formats"][fmt] = {"file_bytes": mesh.stat().st_size, "scene": str(scene)}
        print(f"N={len(tris)}: meshes written in {time.perf_counter() - t0:.1f} s", flush=True)
        del verts, tris
        for fmt in args.formats:
            f = entry["formats"][fmt]
            runs = [luz_run(Path(f["scene"]), 16, 1, work) for _ in range(reps)]
            f["load_runs"] = runs
            print(f"  luz {fmt}: load {med(runs, 'load_s'):.3f} s (BVH {med(runs, 'bvh_s'):.3f} s), "
                  f"{med(runs, 'peak_rss') / entry['triangles']:.0f} B/tri, "
                  f"{med(runs, 'cores'):.2f} cores, loadavg {med(runs, 'loadavg'):.2f}", flush=True)
        if "ply" in args.formats:
            ply = entry["formats"]["ply"]
            r = [luz_run(Path(ply["scene"]), 256, args.spp, work) for _ in range(reps)]
            entry["render_runs"] = r
            print(f"  luz render: {med(r, 'mrays_s'):.2f} Mrays/s", flush=True)
            if mitsuba:
                m = [mitsuba_run(Path(ply["scene"])) for _ in range(reps)]
                entry["mitsuba_runs"] = m
                print(f"  mitsuba llvm load: {med(m, 'load_s'):.3f} s", flush=True)
        if not args.keep:  # 10⁷ triangles are about 0.3 GB of PLY and 0.5 GB of OBJ
            for fmt in args.formats:
                (work / f"bumpy-{n}.{fmt}").unlink()
        results["sizes"].append(entry)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for e in results["sizes"]:
        for f in e["formats"].values():
            f.pop("scene", None)
    out.with_suffix(".json").write_text(json.dumps(results, indent=1) + "\n")
    out.with_suffix(".md").write_text(report(results))
    print(f"wrote {out.with_suffix('.md')} and {out.with_suffix('.json')}")


def report(res):
    lines = [
        "# luz at scale: a bumpy sphere in the Cornell room",
        "",
        f"Made by `validation/scale.py` {res['label']}; {res['cpus']} CPUs, shared. Medians of the runs"
        " (one at 10⁷). `load` is the whole scene load of `luz render`, `BVH` the part of it that"
        " assembled the scene and built its BVH; `µs/tri` is load / triangles; `CPU s` is user + sys"
        " of a 16×16, 1-spp run (almost all load; the measure least disturbed by other work on the"
        " machine) and `cores` that over its wall time; `B/tri` is that run's peak RSS / triangles;"
        f" `Mrays/s` from a 256×256 render at {res['spp']} spp (PLY), against"
        f" {res['bare_mrays_s']:.2f} Mrays/s for the Cornell box itself; `mi load` is Mitsuba 3"
        " llvm_ad_rgb `load_file` of the PLY scene (its BVH included).",
        "",
        "| triangles | format | load s | BVH s | µs/tri | CPU s | cores | peak B/tri | render B/tri | Mrays/s | ÷ box | mi load s | luz ÷ mi | loadavg |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for e in res["sizes"]:
        n = e["triangles"]
        for fmt, f in e["formats"].items():
            r = f["load_runs"]
            load = med(r, "load_s")
            rr = e.get("render_runs") if fmt == "ply" else None
            mr = e.get("mitsuba_runs") if fmt == "ply" else None
            mrays = f"{med(rr, 'mrays_s'):.2f}" if rr else ""
            ratio = f"{med(rr, 'mrays_s') / res['bare_mrays_s']:.2f}" if rr else ""
            rbt = f"{med(rr, 'peak_rss') / n:.0f}" if rr else ""
            mi_load = f"{med(mr, 'load_s'):.3f}" if mr else ""
            mi_ratio = f"{load / med(mr, 'load_s'):.2f}" if mr else ""
            lines.append(
                f"| {n:,} | {fmt} | {load:.3f} | {med(r, 'bvh_s'):.3f} | {load / n * 1e6:.2f} | "
                f"{med(r, 'cpu_s'):.2f} | {med(r, 'cores'):.2f} | {med(r, 'peak_rss') / n:.0f} | {rbt} | {mrays} | {ratio} | "
                f"{mi_load} | {mi_ratio} | {med(r, 'loadavg'):.2f} |")
    lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    main(sys.argv[1:])
