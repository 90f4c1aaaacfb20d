"""Time luz against Mitsuba 3 on the same scene, at equal spp, in one run on this machine.

Usage:
    validation/.venv/bin/python validation/bench.py SCENE.xml [--spp 256] [--repeats 3]
        [--variants scalar_rgb,llvm_ad_rgb] [--out validation/report/bench-NAME]

Builds luz (`--profile`; by default the PGO build of validation/pgo.py), then alternates: luz
renders (`luz render --spp N`, all cores, render time as luz reports it, scene loading
excluded), then Mitsuba's variants through
time_mitsuba.py (warm-up render first, so LLVM kernel compilation is excluded and reported
separately). Medians over --repeats, and the ratio luz time / Mitsuba time per variant
(below 1: luz is faster). Writes OUT.json and OUT.md.
"""

import argparse
import json
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# The binary the bench times: the `dist` profile (fat LTO, one codegen unit; Cargo.toml) built with
# profile-guided optimization (validation/pgo.py), the one a user builds to render with (README).
# `--profile dist` or `--profile release` times another build instead.
LUZ = ROOT / "target" / "pgo" / "luz"


def time_luz(scene, spp, repeats, tmp):
    out = Path(tmp) / "luz.exr"
    times, rates, cpus = [], [], []
    for i in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run([str(LUZ), "render", str(scene), "--spp", str(spp), "--seed", str(i),
                            "-o", str(out), "-q"], capture_output=True, text=True, check=True)
        m = re.search(r"at (\d+) spp in ([0-9.]+) s .*?([0-9.]+) Msamples/s", p.stdout)
        if not m:
            raise SystemExit(f"bench.py: cannot parse luz output: {p.stdout!r}")
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        times.append(float(m.group(2)))
        rates.append(float(m.group(3)) * 1e6)
        print(f"  luz run {i + 1}/{repeats}: {times[-1]:.3f} s (CPU {cpus[-1]:.2f} s, including loading)",
              flush=True)
    return {"median_s": statistics.median(times), "all_s": times, "all_cpu_s": cpus,
            "samples_per_s": statistics.median(rates)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", type=Path)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--variants", default="scalar_rgb,llvm_ad_rgb")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--profile", default="pgo",
                    help="luz binary timed: pgo (default: the dist profile with profile-guided "
                         "optimization, validation/pgo.py, what a user renders with), or a cargo "
                         "profile (dist, release)")
    args = ap.parse_args(argv)
    out = args.out or HERE / "report" / f"bench-{args.scene.stem}"
    out.parent.mkdir(parents=True, exist_ok=True)

    global LUZ
    from pgo import luz_binary
    LUZ = luz_binary(args.profile)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"luz: {args.scene} at {args.spp} spp", flush=True)
        luz = time_luz(args.scene, args.spp, args.repeats, tmp)
        mjson = Path(tmp) / "mitsuba.json"
        subprocess.run([sys.executable, str(HERE / "time_mitsuba.py"), str(args.scene), "--spp", str(args.spp),
                        "--repeats", str(args.repeats), "--variants", args.variants, "--json", str(mjson)],
                       check=True)
        mitsuba = json.loads(mjson.read_text())
        # luz once more after Mitsuba, so a drift in machine load shows up in the spread.
        print("luz again", flush=True)
        luz2 = time_luz(args.scene, args.spp, args.repeats, tmp)
    all_luz = luz["all_s"] + luz2["all_s"]
    luz_median = statistics.median(all_luz)
    luz_cpu = statistics.median(luz["all_cpu_s"] + luz2["all_cpu_s"])
    result = {
        "scene": str(args.scene),
        "spp": args.spp,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "date": time.strftime("%Y-%m-%d %H:%M")},
        "luz": {"median_s": luz_median, "all_s": all_luz, "median_cpu_s": luz_cpu},
        "mitsuba": mitsuba,
        "ratio_luz_over_mitsuba": {v: luz_median / r["median_s"] for v, r in mitsuba.items()},
        "cpu_ratio_luz_over_mitsuba": {v: luz_cpu / statistics.median(r["all_cpu_s"]) for v, r in mitsuba.items()},
    }
    Path(f"{out}.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [f"# {args.scene.name}: luz vs Mitsuba 3 at {args.spp} spp", "",
             f"{os.cpu_count()} cores, {result['machine']['date']}; medians over the repeats "
             "(luz timed before and after Mitsuba); render time only (scene loading and LLVM "
             "kernel compilation excluded).", "",
             "CPU seconds are user+system time of the render (luz's include its scene loading), the "
             "measure that holds when the machine is shared.", "",
             "| renderer | median wall s | all wall s | median CPU s | luz wall / this | luz CPU / this |",
             "|---|---|---|---|---|---|",
             f"| luz | {luz_median:.3f} | {', '.join(f'{t:.2f}' for t in all_luz)} | {luz_cpu:.2f} | 1 | 1 |"]
    for v, r in mitsuba.items():
        mcpu = statistics.median(r["all_cpu_s"])
        lines.append(f"| Mitsuba {v} | {r['median_s']:.3f} | {', '.join(f'{t:.2f}' for t in r['all_s'])} | "
                     f"{mcpu:.2f} | {luz_median / r['median_s']:.3f} | {luz_cpu / mcpu:.3f} |")
    Path(f"{out}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
