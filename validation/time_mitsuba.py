"""Time Mitsuba 3 renders of a scene, per variant, to compare luz's speed against.

Usage:
    validation/.venv/bin/python validation/time_mitsuba.py SCENE.xml \
        [--spp 256] [--variants scalar_rgb,llvm_ad_rgb] [--repeats 3] \
        [--warmup-spp 4] [--cold-cache] [--json OUT.json] [-D key=value ...]

For each listed variant that can be set up here (others are skipped with a note),
the scene is loaded once and rendered:
  1. a warm-up render at --warmup-spp; its wall time, which includes LLVM kernel
     compilation for JIT variants, is reported as first_render_s;
  2. --repeats renders at --spp with mi.render(scene, spp=spp, seed=i), each
     followed by forcing evaluation (dr.eval + sync + conversion to numpy).
The median of (2) and samples/s = width*height*spp/median are reported.

Dr.Jit keeps compiled kernels in an on-disk cache (~/.drjit), so first_render_s of
a scene rendered before mostly measures loading; first_render_compile_s and the
kernel counts (from Dr.Jit's kernel history) tell which happened. --cold-cache
points HOME at an empty temporary directory so kernels are really compiled.
Keep --warmup-spp above 1: Mitsuba builds a different kernel for spp=1.
Timed renders that still compiled kernels are flagged in the output.

Rendering uses Mitsuba's default thread count (all cores). The CPU time of each
timed render is recorded too: CPU/wall well below the core count means the machine
was busy with something else and the timing is suspect. JSON written to --json:
    {variant: {median_s, all_s, first_render_s, first_render_compile_s, spp,
               width, height, samples_per_s, ...}}
"""

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="Mitsuba 3 XML scene")
    ap.add_argument("--spp", type=int, default=256, help="samples per pixel of timed renders (default 256)")
    ap.add_argument("--variants", default="scalar_rgb,llvm_ad_rgb",
                    help="comma-separated variants (default scalar_rgb,llvm_ad_rgb)")
    ap.add_argument("--repeats", type=int, default=3, help="timed renders per variant (default 3)")
    ap.add_argument("--warmup-spp", type=int, default=4, help="spp of the warm-up render (default 4)")
    ap.add_argument("--cold-cache", action="store_true",
                    help="use an empty Dr.Jit kernel cache so first_render_s includes compilation")
    ap.add_argument("--json", help="write results here")
    ap.add_argument("-D", dest="defines", action="append", metavar="KEY=VALUE",
                    help="scene parameter passed to mi.load_file (repeatable)")
    args = ap.parse_args(argv)
    if args.spp < 1 or args.repeats < 1 or args.warmup_spp < 1:
        ap.error("--spp, --repeats and --warmup-spp must be positive")
    return args


def jit_stats(dr, is_jit):
    """Summarise (and clear) Dr.Jit's kernel history: compile seconds and cache use."""
    if not is_jit:
        return {"compile_s": 0.0, "compiled": 0, "from_disk": 0}
    compile_ms, compiled, from_disk = 0.0, 0, 0
    for k in dr.kernel_history():
        if not str(k.get("type", "")).endswith("JIT"):
            continue
        compile_ms += float(k.get("codegen_time", 0.0)) + float(k.get("backend_time", 0.0))
        if not int(k.get("cache_hit", 0)):
            compiled += 1
        elif int(k.get("cache_disk", 0)):
            from_disk += 1
    return {"compile_s": compile_ms / 1000.0, "compiled": compiled, "from_disk": from_disk}


def timed_render(mi, dr, scene, spp, seed):
    """Render and force evaluation; return (wall seconds, CPU seconds, numpy image)."""
    import numpy as np
    c0 = time.process_time()
    t0 = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    arr = np.array(img)
    return time.perf_counter() - t0, time.process_time() - c0, arr


def time_variant(mc, variant, args, defines):
    """Benchmark one (already set) variant; return its result dict."""
    import drjit as dr
    mi = mc.mi
    is_jit = variant.startswith(("llvm", "cuda"))
    if is_jit:
        dr.set_flag(dr.JitFlag.KernelHistory, True)
        dr.kernel_history()  # discard anything recorded so far

    t0 = time.perf_counter()
    scene = mi.load_file(str(args.scene), **defines)
    load_s = time.perf_counter() - t0
    jit_stats(dr, is_jit)

    first_s, _, img = timed_render(mi, dr, scene, args.warmup_spp, 0)
    first = jit_stats(dr, is_jit)
    height, width = img.shape[:2]
    print(f"  load {load_s:.2f} s; first render ({args.warmup_spp} spp) {first_s:.2f} s, "
          f"compile {first['compile_s']:.2f} s ({first['compiled']} kernels compiled, "
          f"{first['from_disk']} from disk cache)", flush=True)

    all_s, all_cpu_s, timed_compile_s, timed_compiled = [], [], 0.0, 0
    for i in range(args.repeats):
        s, cpu_s, _ = timed_render(mi, dr, scene, args.spp, i)
        all_cpu_s.append(cpu_s)
        st = jit_stats(dr, is_jit)
        timed_compile_s += st["compile_s"]
        timed_compiled += st["compiled"]
        all_s.append(s)
        print(f"  render {i + 1}/{args.repeats} ({args.spp} spp, seed {i}): {s:.3f} s "
              f"(CPU {cpu_s:.2f} s = {cpu_s / s:.2f} cores busy)", flush=True)
    if timed_compiled:
        print(f"  warning: timed renders compiled {timed_compiled} kernel(s) "
              f"({timed_compile_s:.2f} s); the warm-up did not cover them", flush=True)
    if is_jit:
        dr.set_flag(dr.JitFlag.KernelHistory, False)

    median_s = statistics.median(all_s)
    result = {
        "median_s": round(median_s, 4),
        "all_s": [round(s, 4) for s in all_s],
        "all_cpu_s": [round(s, 4) for s in all_cpu_s],
        "cores": os.cpu_count(),
        "loadavg_1min_after": round(os.getloadavg()[0], 2),
        "first_render_s": round(first_s, 4),
        "first_render_spp": args.warmup_spp,
        "first_render_compile_s": round(first["compile_s"], 4),
        "first_render_kernels_compiled": first["compiled"],
        "first_render_kernels_from_disk_cache": first["from_disk"],
        "timed_compile_s": round(timed_compile_s, 4),
        "load_s": round(load_s, 4),
        "spp": args.spp,
        "width": int(width),
        "height": int(height),
        "samples_per_s": round(width * height * args.spp / median_s, 1),
    }
    if is_jit:
        result["threads"] = dr.thread_count()
    return result


def main(argv=None):
    args = parse_args(argv)
    if not Path(args.scene).is_file():
        raise SystemExit(f"time_mitsuba.py: no such scene: {args.scene}")
    defines = {}
    for item in args.defines or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"time_mitsuba.py: -D expects key=value, got {item!r}")
        defines[key] = value

    cold_dir = None
    if args.cold_cache:
        # Dr.Jit reads $HOME/.drjit when it initialises; must happen before importing mitsuba.
        cold_dir = tempfile.TemporaryDirectory(prefix="drjit-cold-")
        os.environ["HOME"] = cold_dir.name
    import mitsuba_common as mc

    results = {}
    for variant in [v.strip() for v in args.variants.split(",") if v.strip()]:
        if not mc.setup_variant(variant):
            print(f"{variant}: not available here, skipped", flush=True)
            continue
        if (Path(__file__).resolve().parent / "mitsuba_plugins.py").is_file():
            import mitsuba_plugins  # luz's models Mitsuba lacks (phong, blinn, ward, cooktorrance)
            mitsuba_plugins.register()
        print(f"{variant}:", flush=True)
        r = time_variant(mc, variant, args, defines)
        results[variant] = r
        print(f"  median {r['median_s']:.3f} s at {r['spp']} spp "
              f"({r['width']}x{r['height']}): {r['samples_per_s'] / 1e6:.2f} M samples/s", flush=True)

    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {out}")
    if cold_dir is not None:
        cold_dir.cleanup()
    return 0 if results else 1


if __name__ == "__main__":
    sys.exit(main())
