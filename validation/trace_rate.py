"""Ray queries alone, luz against Mitsuba 3 `llvm_ad_rgb`, on the same rays.

Usage (after `bash validation/setup.sh`):
    validation/.venv/bin/python validation/trace_rate.py [--scenes S ...] [--rays 1048576]
        [--threads 2] [--rounds 3] [--out validation/report/trace_rate.md]

For each scene: Mitsuba samples camera rays through the sensor (uniform film positions) and,
from the points they hit, secondary rays in cosine-distributed directions about the normal on
the camera's side (origins offset by 1e-4 along it): the two kinds of ray a path tracer casts.
Both renderers answer the same rays (written as f32 rows): closest hits (Mitsuba's
`ray_intersect_preliminary`, luz's `Scene::intersect`) and occlusion (`ray_test`,
`Scene::occluded`), and full interactions (`ray_intersect`, luz's `intersect` +
`interaction`). Rounds alternate the two renderers so both see the same machine; rates are
medians over the rounds of each round's median pass (luz: `examples/trace_rate.rs`, 5 passes;
Mitsuba: 5 passes after a warm-up that compiles its kernels). Mitsuba is timed through its
wavefront API (one kernel launch per query over all rays, results written to memory), not
inside its rendering megakernel, so its rates include that launch and memory traffic.
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

KINDS = ["intersect", "occluded", "intersect+interaction"]


def make_rays(mi, scene, n, seed=1):
    """Camera rays and secondary rays of `scene`, each an (n, 6) f32 array of (o, d)."""
    sensor = scene.sensors()[0]
    rng = np.random.default_rng(seed)
    u = rng.random((n, 2)).astype(np.float32)
    ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u[:, 0], u[:, 1]), mi.Point2f(0.5, 0.5))
    cam = np.concatenate([np.array(ray.o).T, np.array(ray.d).T], 1).astype(np.float32)
    si = scene.ray_intersect(ray)
    valid = np.array(si.is_valid())
    p, nrm, d = np.array(si.p).T[valid], np.array(si.n).T[valid], cam[valid, 3:]
    nrm = np.where((np.sum(nrm * d, 1) > 0)[:, None], -nrm, nrm)
    a, b = rng.random(len(p)), rng.random(len(p))
    r, phi = np.sqrt(a), 2 * np.pi * b
    helper = np.where(np.abs(nrm[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    s = np.cross(nrm, helper)
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    t = np.cross(nrm, s)
    dirs = (r * np.cos(phi))[:, None] * s + (r * np.sin(phi))[:, None] * t \
        + np.sqrt(np.maximum(0.0, 1.0 - a))[:, None] * nrm
    sec = np.concatenate([p + 1e-4 * nrm, dirs], 1).astype(np.float32)
    keep = np.all(np.isfinite(sec), 1) & (np.linalg.norm(sec[:, 3:], axis=1) > 0.5)
    return cam[np.all(np.isfinite(cam), 1)], sec[keep]


def mitsuba_rates(mi, dr, scene, rays, passes=5):
    """Median Mrays/s of Mitsuba's three queries on `rays` over `passes` timed passes."""
    o, d = rays[:, :3], rays[:, 3:]
    r = mi.Ray3f(mi.Point3f(o[:, 0], o[:, 1], o[:, 2]), mi.Vector3f(d[:, 0], d[:, 1], d[:, 2]))
    dr.eval(r)
    dr.sync_thread()
    queries = {
        "intersect": lambda: scene.ray_intersect_preliminary(r).t,
        "occluded": lambda: scene.ray_test(r),
        "intersect+interaction": lambda: scene.ray_intersect(r).p,
    }
    out = {}
    for kind, q in queries.items():
        secs = []
        for k in range(passes + 1):
            t0 = time.perf_counter()
            res = q()
            dr.eval(res)
            dr.sync_thread()
            if k > 0:
                secs.append(time.perf_counter() - t0)
        out[kind] = len(rays) / statistics.median(secs) / 1e6
    return out


def luz_rates(binary, scene, path, threads, passes=5):
    p = subprocess.run([str(binary), str(scene), str(path), str(threads), str(passes)],
                       capture_output=True, text=True, check=True)
    out = {}
    for line in p.stdout.splitlines():
        w = line.split()
        out[w[0]] = float(w[1])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="*", default=["scenes/cornell-box.xml", "scenes/ply-meshes.xml",
                                                    "scenes/bsdfs/blinn-spheres.xml"])
    ap.add_argument("--rays", type=int, default=1 << 20)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "report" / "trace_rate.md"))
    args = ap.parse_args(argv)

    subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-cli", "--example", "trace_rate"],
                   cwd=ROOT, check=True)
    binary = ROOT / "target" / "release" / "examples" / "trace_rate"
    from mitsuba_common import setup_variant
    if not setup_variant("llvm_ad_rgb"):
        sys.exit("llvm_ad_rgb is not available (see validation/README.md)")
    if (HERE / "mitsuba_plugins.py").is_file():
        import mitsuba_plugins  # luz's models Mitsuba lacks (phong, blinn, ward, cooktorrance)
        mitsuba_plugins.register()
    import drjit as dr
    import mitsuba as mi
    dr.set_thread_count(args.threads)

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene_path in args.scenes:
            scene = mi.load_file(str(ROOT / scene_path))
            cam, sec = make_rays(mi, scene, args.rays)
            for kind_name, rays in (("camera", cam), ("secondary", sec)):
                f = Path(tmp) / f"{kind_name}.f32"
                rays.tofile(f)
                mi_r, luz_r = {k: [] for k in KINDS}, {k: [] for k in KINDS}
                for _ in range(args.rounds):
                    m = mitsuba_rates(mi, dr, scene, rays)
                    lz = luz_rates(binary, ROOT / scene_path, f, args.threads)
                    for k in KINDS:
                        mi_r[k].append(m[k])
                        luz_r[k].append(lz[k])
                for k in KINDS:
                    lm, mm = statistics.median(luz_r[k]), statistics.median(mi_r[k])
                    rows.append((scene_path, kind_name, len(rays), k, lm, mm))
                    print(f"{scene_path} {kind_name:9s} {k:22s} luz {lm:7.2f}  mitsuba {mm:7.2f}  "
                          f"luz/mitsuba {lm / mm:5.2f}", flush=True)

    lines = ["# Ray queries alone: luz against Mitsuba 3 llvm_ad_rgb", "",
             f"Made by `validation/trace_rate.py` ({args.threads} threads, {args.rounds} alternating "
             "rounds; method in its docstring). M rays/s; Mitsuba's through its wavefront API.", "",
             "| scene | rays | n | query | luz | Mitsuba llvm | luz ÷ Mitsuba |", "|---|---|---:|---|---:|---:|---:|"]
    for s, kind_name, n, k, lm, mm in rows:
        lines.append(f"| {s} | {kind_name} | {n} | {k} | {lm:.2f} | {mm:.2f} | {lm / mm:.2f} |")
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
