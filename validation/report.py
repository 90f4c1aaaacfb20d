"""Cross-check every scene against Mitsuba 3 and report error against run time.

Usage (after `bash validation/setup.sh`):
    validation/.venv/bin/python validation/report.py [--scenes PATTERN ...] [--spp-max 256]
        [--variants scalar_rgb,llvm_ad_rgb] [--time-cap SECONDS] [--repeats 5]
        [--repeat-variants llvm_ad_rgb] [--ref-spp 1024]
        [--ref-passes 16] [--existing-only] [--out validation/report]

For every scene under scenes/ (or those whose path contains one of --scenes' substrings):
  1. reference: the reference whose JSON names this scene is brought up to date by calling
     validation/reference.py with the spp/passes/variant/defines recorded in it (it returns at
     once when up to date, re-renders when the scene changed); a scene without one gets a new
     reference at --ref-spp/--ref-passes (llvm_ad_rgb), named after its path under scenes/;
  2. luz images and bias verdict: 8 independent `luz render` runs (seeds 1000..1007) of
     spp-max/8 spp each; their mean is compared with the reference (relMSE, RMSE, false-colour
     error map) and their 16x16-pixel block means with the reference's per-pass block means
     (Welch t-test per block and channel, Bonferroni at alpha = 0.01 over the scene's tests);
  3. error against run time: `luz converge` (cumulative schedule 1, 2, 4, ... spp-max, all
     cores) and, for each Mitsuba variant, independent renders at the same schedule (seeds
     10000+, all cores; warm-up renders at 1 and 4 spp first, and any kernel compilation a timed
     render still does is measured from Dr.Jit's kernel history and subtracted, recorded as
     compile_s); a Mitsuba step whose render took more than --time-cap/2 s ends its schedule;
  4. efficiency = 1 / (relMSE x seconds) at every schedule point, and the luz / Mitsuba
     efficiency ratio per scene as the median over the schedule points both reached (spp >= 4,
     where per-render overheads no longer dominate);
  5. paired rounds (--repeats, default 5, against --repeat-variants, default llvm_ad_rgb): at
     spp-max, one luz render then one Mitsuba render per round, each with its own seed; the
     paired efficiency ratio is (median of Mitsuba s / luz s over the rounds) / (mean luz relMSE
     / mean Mitsuba relMSE): the two renders of a round see the same machine, and means over
     seeds tame a single render's heavy-tailed relMSE; beside it the same ratio against the
     converged image (the reference's own noise, from its variance of its mean, taken out of
     both means: `reference_floor`).

Defines named ref_* in a reference's JSON condition the scene for Mitsuba only (see
validation/README.md): luz renders with the scene's own defaults for them.

Written to --out: README.md (tables and images), summary.json and summary.csv (all numbers),
and per scene a directory with luz.png, mitsuba.png, error.png, convergence.png,
convergence.csv (all curves) and luz-converge.csv. The 1-minute load average and the CPU
seconds of every render are recorded next to its wall time: the machine may be shared, so
quote ratios and medians, and distrust timings whose CPU/wall is far below the core count.
"""

import argparse
import csv
import json
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# The binary the bench times: the `dist` profile (fat LTO, one codegen unit; Cargo.toml) built with
# profile-guided optimization (validation/pgo.py), the one a user builds to render with (README).
# `--profile dist` or `--profile release` times another build instead.
LUZ = ROOT / "target" / "pgo" / "luz"
REFS = HERE / "references"
ALPHA = 0.01
TEST_BLOCK = 16
LUZ_PASSES = 8
# Block means closer than this (relative) are not tested; see bias_verdict.
EQUAL_REL = 1e-3


# ---------------------------------------------------------------- statistics (no scipy here)

def _betacf(a, b, x):
    """Continued fraction of the regularized incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        de = d * c
        h *= de
        if abs(de - 1.0) < 1e-14:
            break
    return h


def betainc(a, b, x):
    """Regularized incomplete beta I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def welch_p(xa, xb):
    """Two-sided Welch t-test p-value of equal means for two samples (1-D arrays)."""
    na, nb = len(xa), len(xb)
    ma, mb = float(np.mean(xa)), float(np.mean(xb))
    sa, sb = float(np.var(xa, ddof=1)) / na, float(np.var(xb, ddof=1)) / nb
    se2 = sa + sb
    if se2 <= 0.0:
        return 1.0 if ma == mb else 0.0
    t = (ma - mb) / math.sqrt(se2)
    df = se2 * se2 / (sa * sa / (na - 1) + sb * sb / (nb - 1))
    df = max(df, 1.0)
    return betainc(df / 2.0, 0.5, df / (df + t * t))


def block_means(img, block):
    h, w = img.shape[0] // block, img.shape[1] // block
    return img[:h * block, :w * block, :3].reshape(h, block, w, block, 3).mean(axis=(1, 3))


def rel_mse(img, ref):
    """As luz_validate::rel_mse: mean over pixels and RGB of (x - r)^2 / (r^2 + 1e-2)."""
    x, r = img[..., :3].astype(np.float64), ref[..., :3].astype(np.float64)
    return float(np.mean((x - r) ** 2 / (r * r + 1e-2)))


def reference_floor(ref, var_of_mean):
    """The reference's own share of every relMSE against it: for an image x independent of the
    reference r (both unbiased), E[(x - r)^2] = E[(x - mu)^2] + Var(r), so the mean over pixels of
    Var(r) / (r^2 + 1e-2), from the reference's variance of its mean (`NAME.var.exr`, over its
    passes), is what relMSE adds on top of the error against the converged image. A heavy-tailed
    reference's pass variance tends to be an underestimate, so subtracting it under-corrects."""
    r = ref[..., :3].astype(np.float64)
    return float(np.mean(var_of_mean[..., :3].astype(np.float64) / (r * r + 1e-2)))


def corrected(rel, floor):
    """relMSE against the converged image (the reference's floor removed), or None where the
    render's error is too close to the floor to be resolved (below twice it)."""
    return rel - floor if floor is not None and rel >= 2.0 * floor else None


def rmse(img, ref):
    return float(np.sqrt(np.mean((img[..., :3].astype(np.float64) - ref[..., :3]) ** 2)))


def bias_verdict(ours, theirs):
    """Per-block, per-channel Welch tests of two lists of (H, W, 3) block-mean arrays."""
    a, b = np.stack(ours), np.stack(theirs)
    tests = a.shape[1] * a.shape[2] * 3
    threshold = ALPHA / tests
    min_p, failures = 1.0, 0
    for y in range(a.shape[1]):
        for x in range(a.shape[2]):
            for c in range(3):
                xa, xb = a[:, y, x, c], b[:, y, x, c]
                # Constant regions (a uniform sky) have near-zero variances on both sides, where
                # rounding alone would count as bias: luz's EXR holds the film's component format
                # (float16 for some scenes: relative spacing 2^-11), Mitsuba's float32.
                if abs(xa.mean() - xb.mean()) <= EQUAL_REL * max(abs(xa.mean()), abs(xb.mean())):
                    continue
                p = welch_p(xa, xb)
                min_p = min(min_p, p)
                failures += p < threshold
    return {"tests": tests, "alpha": ALPHA, "min_p": min_p, "biased_blocks": int(failures),
            "passed": failures == 0}


# ---------------------------------------------------------------- helpers

def schedule(spp_max):
    s, n = [], 1
    while n <= spp_max:
        s.append(n)
        n *= 2
    if s[-1] != spp_max:
        s.append(spp_max)
    return s


def loadavg():
    return round(os.getloadavg()[0], 2)


def find_reference(scene_rel):
    for j in sorted(REFS.glob("*.json")):
        try:
            meta = json.loads(j.read_text())
        except ValueError:
            continue
        if meta.get("scene") == scene_rel:
            return j, meta
    return None, None


def ensure_reference(scene_rel, args):
    """Run reference.py for the scene (up to date: returns at once). Returns (json path, meta)."""
    j, meta = find_reference(scene_rel)
    cmd = [sys.executable, str(HERE / "reference.py"), str(ROOT / scene_rel)]
    if meta is not None:
        cmd += ["--spp", str(meta["spp"]), "--passes", str(meta["passes"]),
                "--block", str(meta.get("block", 8)), "--variant", meta["variant"],
                "--seed-base", str(meta.get("seed_base", 0)), "--out", str(j.with_suffix(".exr"))]
        for k, v in (meta.get("defines") or {}).items():
            cmd += ["-D", f"{k}={v}"]
    else:
        name = Path(scene_rel).relative_to("scenes").with_suffix("").as_posix().replace("/", "-")
        j = REFS / f"{name}.json"
        cmd += ["--spp", str(args.ref_spp), "--passes", str(args.ref_passes), "--out", str(REFS / f"{name}.exr")]
    print("  " + " ".join(str(c) for c in cmd[1:]), flush=True)
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    last = (p.stdout.strip().splitlines() or [""])[-1]
    print(f"  reference: {last}", flush=True)
    if p.returncode != 0:
        raise RuntimeError(f"reference.py failed: {p.stderr.strip()[-600:]}")
    return j, json.loads(j.read_text())


def luz_defines(meta):
    return [(k, v) for k, v in (meta.get("defines") or {}).items() if not k.startswith("ref_")]


def d_args(defines):
    out = []
    for k, v in defines:
        out += ["-D", f"{k}={v}"]
    return out


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def save_png(path, img):
    import matplotlib.pyplot as plt
    x = np.clip(np.nan_to_num(img[..., :3]), 0.0, 1.0)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    plt.imsave(path, x)


def save_error_map(path, img, ref):
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    e = np.mean((img[..., :3] - ref[..., :3]) ** 2 / (ref[..., :3] ** 2 + 1e-2), axis=2)
    fig, ax = plt.subplots(figsize=(5, 4.2 * e.shape[0] / e.shape[1] + 0.4))
    lo = max(float(np.percentile(e[e > 0], 1)) if np.any(e > 0) else 1e-6, 1e-8)
    im = ax.imshow(np.maximum(e, lo), cmap="inferno", norm=LogNorm(vmin=lo, vmax=max(e.max(), lo * 10)))
    ax.set_axis_off()
    ax.set_title("per-pixel relMSE, luz vs reference")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------- renders

def luz_render_once(scene, defines, spp, seed, tmp):
    """One `luz render` (all cores); returns (image, render wall seconds as luz reports them, scene
    load excluded, NaN/Inf count, Msamples/s, Mrays/s, load seconds)."""
    from mitsuba_common import read_exr
    out = Path(tmp) / "luz.exr"
    p = subprocess.run([str(LUZ), "render", str(scene), "--spp", str(spp), "--seed", str(seed),
                        "-o", str(out), "-q"] + d_args(defines), capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"luz render failed: {p.stderr.strip()[-600:]}")
    # "... at N spp in S s (load ...) ..., K NaN/Inf samples -> ..."
    words = p.stdout.split()
    return (read_exr(out).astype(np.float64), float(words[words.index("in") + 1]),
            int(words[words.index("NaN/Inf") - 1]), float(words[words.index("Msamples/s,") - 1]),
            float(words[words.index("Mrays/s,") - 1]), float(words[words.index("(load") + 1]))


def luz_passes(scene, defines, spp, tmp):
    """LUZ_PASSES independent luz renders; returns (list of images, wall seconds, NaN/Inf count,
    speed: medians of Msamples/s, Mrays/s and load seconds as luz reports them)."""
    imgs, wall, bad = [], 0.0, 0
    rates, rays, loads = [], [], []
    for k in range(LUZ_PASSES):
        img, secs, nonfinite, rate, ray, load = luz_render_once(scene, defines, spp, 1000 + k, tmp)
        wall += secs
        bad += nonfinite
        rates.append(rate)
        rays.append(ray)
        loads.append(load)
        imgs.append(img)
    speed = {"Msamples_per_s": statistics.median(rates), "Mrays_per_s": statistics.median(rays),
             "load_s": statistics.median(loads)}
    return imgs, wall, bad, speed


def luz_converge(scene, defines, ref_exr, spp_max, out_csv):
    load0, cpu0 = loadavg(), child_cpu()
    p = subprocess.run([str(LUZ), "converge", str(scene), "--ref", str(ref_exr), "--spp-max", str(spp_max),
                        "--seed", "2000", "-o", str(out_csv), "-q"] + d_args(defines),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"luz converge failed: {p.stderr.strip()[-600:]}")
    rows = []
    with open(out_csv) as f:
        for r in csv.DictReader(f):
            rows.append({"spp": int(r["spp"]), "seconds": float(r["seconds"]),
                         "relMSE": float(r["relMSE"]), "RMSE": float(r["RMSE"])})
    return {"rows": rows, "cpu_s": round(child_cpu() - cpu0, 3), "loadavg_before": load0,
            "loadavg_after": loadavg()}


def mitsuba_schedule(variant, scene, defines, ref, spp_max, time_cap, luz_once=None, repeats=0):
    """Independent Mitsuba renders at the geometric schedule, timed (compilation excluded); then,
    when `repeats` > 0, that many rounds at spp-max of one luz render (`luz_once(k)` returns its
    seconds and relMSE) followed by one Mitsuba render, each with a seed of its own (see
    `paired_ratios`)."""
    import mitsuba_common as mc
    from time_mitsuba import jit_stats, timed_render
    if not mc.setup_variant(variant):
        return {"error": f"{variant} is not available here"}
    if (HERE / "mitsuba_plugins.py").is_file():
        import mitsuba_plugins  # luz's models Mitsuba lacks (phong, blinn, ward, cooktorrance)
        mitsuba_plugins.register()
    import drjit as dr
    mi = mc.mi
    is_jit = variant.startswith(("llvm", "cuda"))
    if is_jit:
        dr.set_flag(dr.JitFlag.KernelHistory, True)
    t0 = time.perf_counter()
    scene_obj = mi.load_file(str(scene), **dict(defines))
    load_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for warm in (1, 4):
        timed_render(mi, dr, scene_obj, warm, 99)
    warmup_s = time.perf_counter() - t0
    warm_st = jit_stats(dr, is_jit)
    rows = []
    for k, spp in enumerate(schedule(spp_max)):
        load0 = loadavg()
        wall, cpu, img = timed_render(mi, dr, scene_obj, spp, 10000 + k)
        st = jit_stats(dr, is_jit)
        secs = max(wall - st["compile_s"], 1e-6)
        img = np.asarray(img, dtype=np.float64)[..., :3]
        rows.append({"spp": spp, "seconds": round(secs, 5), "wall_s": round(wall, 5),
                     "compile_s": round(st["compile_s"], 4), "cpu_s": round(cpu, 3),
                     "loadavg_before": load0, "relMSE": rel_mse(img, ref), "RMSE": rmse(img, ref)})
        print(f"    {variant} {spp:>5} spp: {secs:8.3f} s (compile {st['compile_s']:.2f} s, "
              f"CPU/wall {cpu / max(wall, 1e-9):.2f}) relMSE {rows[-1]['relMSE']:.3e}", flush=True)
        if time_cap and wall > time_cap / 2:
            break
    paired = []
    # Rounds only when the schedule reached spp-max (a --time-cap cut means it is too slow here).
    if repeats and luz_once and rows and rows[-1]["spp"] == spp_max:
        for k in range(repeats):
            l_s, l_rel = luz_once(k)
            wall, cpu, img = timed_render(mi, dr, scene_obj, spp_max, 20000 + k)
            st = jit_stats(dr, is_jit)
            img = np.asarray(img, dtype=np.float64)[..., :3]
            paired.append({"luz_s": round(l_s, 5), "luz_relMSE": l_rel,
                           "s": round(max(wall - st["compile_s"], 1e-6), 5), "relMSE": rel_mse(img, ref)})
        p = paired_ratios(paired)
        print(f"    {variant} {repeats} paired rounds at {spp_max} spp: time ratio {p['time']:.2f}, "
              f"relMSE ratio {p['relMSE']:.2f}, efficiency ratio {p['efficiency']:.2f}", flush=True)
    if is_jit:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    return {"rows": rows, "load_s": round(load_s, 4), "warmup_s": round(warmup_s, 4),
            "warmup_compile_s": round(warm_st["compile_s"], 4), "paired": paired}


def paired_ratios(paired, floor=None):
    """The --repeats rounds' ratios: time = median over rounds of Mitsuba s ÷ luz s (each round's
    two renders run back to back, so the machine's drift over minutes divides out); relMSE = mean
    of luz's relMSEs ÷ mean of Mitsuba's (means over independent seeds: a single render's relMSE is
    heavy-tailed on some scenes); efficiency = time ÷ relMSE. With the reference's `floor`, also
    the same ratios against the converged image (`relMSE_conv`, `efficiency_conv`: each mean less
    the floor; None where luz's mean is below twice the floor)."""
    if not paired:
        return None
    t = statistics.median(r["s"] / r["luz_s"] for r in paired)
    l_mean = statistics.mean(r["luz_relMSE"] for r in paired)
    m_mean = statistics.mean(r["relMSE"] for r in paired)
    e = l_mean / m_mean
    out = {"time": t, "relMSE": e, "efficiency": t / e, "rounds": len(paired)}
    lc, mc = corrected(l_mean, floor), corrected(m_mean, floor)
    out["relMSE_conv"] = lc / mc if lc and mc else None
    out["efficiency_conv"] = t / out["relMSE_conv"] if out["relMSE_conv"] else None
    return out


def efficiency_ratio(luz_rows, other_rows, floor=None):
    """Median over common spp >= 4 of (1/(relMSE s))_luz / (1/(relMSE s))_other; with the
    reference's `floor`, of the relMSEs against the converged image instead, a point where either
    is not resolved (see `corrected`) keeping its raw ratio."""
    other = {r["spp"]: r for r in other_rows}
    ratios = []
    for r in luz_rows:
        o = other.get(r["spp"])
        if o and r["spp"] >= 4 and r["relMSE"] > 0 and o["relMSE"] > 0:
            lr, orl = r["relMSE"], o["relMSE"]
            lc, oc = corrected(lr, floor), corrected(orl, floor)
            if lc and oc:
                lr, orl = lc, oc
            ratios.append((orl * o["seconds"]) / (lr * r["seconds"]))
    return (statistics.median(ratios) if ratios else None), len(ratios)


def plot_convergence(path, curves, title):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, rows in curves.items():
        if rows:
            ax.loglog([r["seconds"] for r in rows], [r["relMSE"] for r in rows], "o-", ms=3, label=name)
    ax.set_xlabel("wall seconds (scene loading and JIT compilation excluded)")
    ax.set_ylabel("relMSE vs reference")
    ax.set_title(title)
    from matplotlib.ticker import NullFormatter
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------- main

def process(scene_rel, args, tmp):
    from mitsuba_common import read_exr
    print(f"{scene_rel}:", flush=True)
    res = {"scene": scene_rel}
    xml = (ROOT / scene_rel).read_text(errors="replace")
    # Mitsuba renders these through validation/mitsuba_plugins.py: Python BSDFs, so its timings
    # (scalar_rgb above all: a Python call per sample) say nothing about Mitsuba's speed.
    res["mitsuba_python_plugins"] = any(f'type="{t}"' in xml for t in ("phong", "blinn", "ward", "cooktorrance"))
    json_path, meta = ensure_reference(scene_rel, args)
    name = json_path.stem
    res.update(name=name, reference={k: meta.get(k) for k in
                                     ("variant", "spp", "passes", "width", "height", "defines", "mitsuba_version")})
    ref = read_exr(json_path.with_name(meta["mean_exr"])).astype(np.float64)
    var_exr = json_path.with_name(meta.get("variance_exr") or f"{name}.var.exr")
    floor = reference_floor(ref, read_exr(var_exr).astype(np.float64)) if var_exr.is_file() else None
    res["reference"]["relMSE_floor"] = floor
    stacked = read_exr(json_path.with_name(meta["passes_exr"])).astype(np.float64)
    factor = TEST_BLOCK // meta["block"]
    rows = stacked.shape[0] // meta["passes"]
    ref_blocks = []
    for k in range(meta["passes"]):
        b = stacked[k * rows:(k + 1) * rows, :, :3]
        h, w = b.shape[0] // factor, b.shape[1] // factor
        ref_blocks.append(b[:h * factor, :w * factor].reshape(h, factor, w, factor, 3).mean(axis=(1, 3)))
    out = args.out / name
    out.mkdir(parents=True, exist_ok=True)
    scene = ROOT / scene_rel
    defines = luz_defines(meta)

    spp_pass = max(2, args.spp_max // LUZ_PASSES)
    imgs, luz_wall, nonfinite, res["luz_speed"] = luz_passes(scene, defines, spp_pass, tmp)
    mean = np.mean(imgs, axis=0)
    save_png(out / "luz.png", mean)
    save_png(out / "mitsuba.png", ref)
    save_error_map(out / "error.png", mean, ref)
    verdict = bias_verdict([block_means(i, TEST_BLOCK) for i in imgs], ref_blocks)
    ch_luz = [float(np.mean([block_means(i, TEST_BLOCK)[..., c].mean() for i in imgs])) for c in range(3)]
    ch_ref = [float(np.mean([b[..., c].mean() for b in ref_blocks])) for c in range(3)]
    res["luz_images"] = {"spp": spp_pass * LUZ_PASSES, "passes": LUZ_PASSES, "wall_s": round(luz_wall, 3),
                         "nonfinite": nonfinite, "relMSE": rel_mse(mean, ref), "RMSE": rmse(mean, ref),
                         "channel_mean_rel_diff": [a / b - 1.0 if b else None for a, b in zip(ch_luz, ch_ref)]}
    res["bias"] = verdict
    print(f"  luz {spp_pass * LUZ_PASSES} spp: relMSE {res['luz_images']['relMSE']:.3e}, bias "
          f"{'pass' if verdict['passed'] else 'FAIL'} ({verdict['biased_blocks']} of {verdict['tests']}, "
          f"min p {verdict['min_p']:.2e}), {nonfinite} NaN/Inf", flush=True)

    res["luz"] = luz_converge(scene, defines, json_path.with_name(meta["mean_exr"]), args.spp_max,
                              out / "luz-converge.csv")
    curves = {"luz": res["luz"]["rows"]}
    res["mitsuba"] = {}
    def luz_once(k):
        img, secs, *_ = luz_render_once(scene, defines, args.spp_max, 3000 + k, tmp)
        return secs, rel_mse(img, ref)

    for v in args.variants:
        # Mitsuba renders the file as the reference did, ref_* defines included (the conditioned
        # scene): its timing is that of the scene it can render correctly.
        r = mitsuba_schedule(v, scene, sorted((meta.get("defines") or {}).items()), ref, args.spp_max,
                             args.time_cap, luz_once, args.repeats if v in args.repeat_variants else 0)
        res["mitsuba"][v] = r
        curves[f"Mitsuba {v}"] = r.get("rows", [])
    res["efficiency"] = {}
    for v in args.variants:
        ratio, n = efficiency_ratio(res["luz"]["rows"], res["mitsuba"][v].get("rows", []))
        conv, _ = efficiency_ratio(res["luz"]["rows"], res["mitsuba"][v].get("rows", []), floor)
        res["efficiency"][v] = {"luz_over_mitsuba_median": ratio, "luz_over_mitsuba_median_conv": conv,
                                "points": n, "paired": paired_ratios(res["mitsuba"][v].get("paired"), floor)}
    for name_, rows_ in curves.items():
        for r in rows_:
            r["efficiency"] = 1.0 / (r["relMSE"] * r["seconds"]) if r["relMSE"] > 0 else None
    plot_convergence(out / "convergence.png", curves, f"{name}: relMSE vs time")
    with open(out / "convergence.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["renderer", "spp", "seconds", "relMSE", "RMSE", "efficiency"])
        for name_, rows_ in curves.items():
            for r in rows_:
                w.writerow([name_, r["spp"], r["seconds"], r["relMSE"], r["RMSE"], r["efficiency"]])
    return res


def fmt(x, spec=".3g"):
    return "—" if x is None else format(x, spec)


def known_wrong_references():
    """Reference names listed in WRONG_REFERENCES of tests/all_scenes_vs_mitsuba.rs: references
    shown (there, with the evidence) to be wrong, which the CI test asserts still disagree."""
    text = (ROOT / "tests" / "all_scenes_vs_mitsuba.rs").read_text()
    start = text.find("const WRONG_REFERENCES")
    block = text[start:text.find("];", start)] if start >= 0 else ""
    return set(re.findall(r'\(\s*"([^"]+)",', block))


def speed_table(results, args):
    """Per scene, at spp-max: seconds and throughput of each renderer, whole-process extras (load;
    Mitsuba's warm-up renders, which compile its kernels), and luz's ratios."""
    lines = ["", "## Speed at spp-max", "",
             f"At {args.spp_max} spp (the last schedule point), luz built with `--profile {args.profile}`: render seconds (luz: `luz converge`'s step; "
             "Mitsuba: one timed render, kernel compilation excluded), Msamples/s (luz as it reports it over "
             "its 8 bias-test renders, median; Mitsuba: pixels × spp / seconds), Mrays/s (luz's count of "
             "ray queries; Mitsuba does not report one), scene load seconds, Mitsuba's warm-up "
             "renders at 1 and 4 spp (the JIT compile, from Dr.Jit's on-disk cache when warm), and luz's "
             "ratios: time = Mitsuba s ÷ luz s (above 1: luz is faster), relMSE = luz ÷ Mitsuba at equal "
             "spp (one render each here; `variance.md` has intervals), efficiency as in the table above.", ""]
    head = "| scene | luz s | luz Msamples/s | luz Mrays/s | luz load s |"
    rule = "|---|---|---|---|---|"
    for v in args.variants:
        head += f" {v} s | {v} Msamples/s | {v} load s | {v} warm-up s | time {v} ÷ luz | relMSE luz ÷ {v} | efficiency luz ÷ {v} |"
        rule += "---|---|---|---|---|---|---|"
    lines += [head, rule]
    for r in results:
        last = r["luz"]["rows"][-1] if r["luz"]["rows"] else None
        sp = r.get("luz_speed", {})
        star = " (py)" if r.get("mitsuba_python_plugins") else ""
        row = (f"| {r['name']}{star} | {fmt(last and last['seconds'], '.3f')} | {fmt(sp.get('Msamples_per_s'), '.2f')} | "
               f"{fmt(sp.get('Mrays_per_s'), '.2f')} | {fmt(sp.get('load_s'), '.2f')} |")
        w, h = r["reference"]["width"], r["reference"]["height"]
        for v in args.variants:
            m = r["mitsuba"][v]
            mrows = {x["spp"]: x for x in m.get("rows", [])}
            o = mrows.get(last["spp"]) if last else None
            rate = w * h * o["spp"] / o["seconds"] / 1e6 if o else None
            tr = o["seconds"] / last["seconds"] if o and last["seconds"] > 0 else None
            er = last["relMSE"] / o["relMSE"] if o and o["relMSE"] > 0 else None
            row += (f" {fmt(o and o['seconds'], '.3f')} | {fmt(rate, '.2f')} | {fmt(m.get('load_s'), '.2f')} | "
                    f"{fmt(m.get('warmup_s'), '.2f')} | {fmt(tr, '.2f')} | {fmt(er, '.2f')} | "
                    f"{fmt(r['efficiency'][v]['luz_over_mitsuba_median'], '.2f')} |")
        lines.append(row)
    effs = {v: [r["efficiency"][v]["luz_over_mitsuba_median"] for r in results
                if r["efficiency"][v]["luz_over_mitsuba_median"] is not None and not r.get("mitsuba_python_plugins")]
            for v in args.variants}
    for v, e in effs.items():
        if e:
            lines += ["", f"Median efficiency ratio luz ÷ {v} over the {len(e)} scenes Mitsuba renders natively: "
                      f"{statistics.median(e):.2f} (min {min(e):.2f}, max {max(e):.2f}; "
                      f"{sum(x >= 2 for x in e)} scenes at 2 or more)."]
    return lines + paired_table(results, args)


def paired_table(results, args):
    """The --repeats rounds (see `paired_ratios`), per scene and repeated variant."""
    vs = [v for v in args.variants if v in args.repeat_variants]
    if not args.repeats or not vs:
        return []
    lines = ["", "## Paired rounds at spp-max", "",
             f"{args.repeats} rounds per scene at {args.spp_max} spp, each one `luz render` (all cores, its "
             "render time as luz reports it, load excluded) immediately followed by one Mitsuba render "
             "(kernel compilation excluded), every render with a seed of its own: time = median over the "
             "rounds of Mitsuba s ÷ luz s (the two renders of a round see the same machine, so drift "
             "over minutes divides out); relMSE = luz's mean ÷ Mitsuba's mean over the rounds (a mean over "
             "independent renders, not one heavy-tailed render); efficiency = time ÷ relMSE. This is "
             "the less noisy of the two efficiency ratios; the schedule's (above) uses one render per "
             "point. *Against the converged image*: the same ratios with the reference's own noise "
             "taken out of both means (`ref floor`: the mean over pixels of the reference's variance "
             "of its mean ÷ (r² + 0.01), which every relMSE against it contains — E[(x − r)²] = "
             "E[(x − μ)²] + Var(r) for independent unbiased x and r); — where luz's mean is below "
             "twice the floor (not resolved by this reference).", ""]
    head, rule = "| scene | ref floor |", "|---|---|"
    for v in vs:
        head += (f" luz s (median) | {v} s (median) | time {v} ÷ luz | relMSE luz ÷ {v} | efficiency luz ÷ {v} |"
                 f" relMSE luz ÷ {v}, converged | efficiency luz ÷ {v}, converged |")
        rule += "---|---|---|---|---|---|---|"
    lines += [head, rule]
    summary = {v: [] for v in vs}
    summary_conv = {v: [] for v in vs}
    for r in results:
        star = " (py)" if r.get("mitsuba_python_plugins") else ""
        row = f"| {r['name']}{star} | {fmt(r['reference'].get('relMSE_floor'), '.2e')} |"
        for v in vs:
            rounds = r["mitsuba"][v].get("paired") or []
            p = r["efficiency"][v].get("paired")
            if not p:
                row += " — | — | — | — | — | — | — |"
                continue
            if not r.get("mitsuba_python_plugins"):
                summary[v].append(p["efficiency"])
                # A scene the floor does not resolve counts with its raw ratio.
                summary_conv[v].append(p.get("efficiency_conv") or p["efficiency"])
            row += (f" {statistics.median(x['luz_s'] for x in rounds):.3f} | "
                    f"{statistics.median(x['s'] for x in rounds):.3f} | {p['time']:.2f} | {p['relMSE']:.2f} | "
                    f"{p['efficiency']:.2f} | {fmt(p.get('relMSE_conv'), '.2f')} | "
                    f"{fmt(p.get('efficiency_conv'), '.2f')} |")
        lines.append(row)
    for v, e in summary.items():
        if e:
            c = summary_conv[v]
            lines += ["", f"Paired efficiency ratio luz ÷ {v}, median over the {len(e)} scenes Mitsuba renders "
                      f"natively: **{statistics.median(e):.2f}** (min {min(e):.2f}, max {max(e):.2f}; "
                      f"{sum(x >= 2 for x in e)} scenes at 2 or more); against the converged image "
                      f"(a scene the floor does not resolve with its raw ratio): **{statistics.median(c):.2f}** "
                      f"(min {min(c):.2f}, max {max(c):.2f}; {sum(x >= 2 for x in c)} scenes at 2 or more)."]
    return lines


def write_readme(out, results, args, wall_total, failures):
    lines = ["# luz vs Mitsuba 3: cross-check report", "",
             f"Generated by `validation/report.py` ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}), "
             f"spp-max {args.spp_max}, Mitsuba variants {', '.join(args.variants) or 'none'}, "
             f"{os.cpu_count()} cores, total run {wall_total / 60:.1f} min. "
             "Commands, method and caveats: [validation/README.md](../README.md).", "",
             "relMSE = mean over pixels and RGB of (x − r)² / (r² + 0.01) against the Mitsuba "
             "reference (which has noise of its own: relMSE cannot fall below the reference's). "
             "Efficiency = 1 / (relMSE × seconds); the ratio is luz's ÷ Mitsuba's at equal spp, median "
             "over the schedule points with spp ≥ 4 (above 1: luz reaches a given error sooner). "
             "Bias: Welch t-test per 16×16-pixel block and channel of 8 independent luz renders "
             "against the reference's passes, α = 0.01 Bonferroni over the scene's tests.", "",
             "| scene | size | luz spp | relMSE | RMSE | mean Δ (R, G, B) | bias | NaN/Inf | "
             + " | ".join(f"luz ÷ {v}" for v in args.variants) + " | load |",
             "|---|---|---|---|---|---|---|---|" + "---|" * len(args.variants) + "---|"]
    wrong = known_wrong_references()
    for r in results:
        li, b = r["luz_images"], r["bias"]
        d = ", ".join(f"{100 * x:+.2f}%" for x in li["channel_mean_rel_diff"] if x is not None)
        verdict = (f"pass (min p {b['min_p']:.1e})" if b["passed"]
                   else f"**FAIL** {b['biased_blocks']}/{b['tests']} (min p {b['min_p']:.1e})")
        if r["name"] in wrong:
            verdict += " — reference known wrong †"
        star = " (py)" if r.get("mitsuba_python_plugins") else ""
        effs = " | ".join(fmt(r["efficiency"][v]["luz_over_mitsuba_median"], ".2f") + star for v in args.variants)
        loads = [r["luz"]["loadavg_before"]] + [x["loadavg_before"] for v in args.variants
                                                for x in r["mitsuba"][v].get("rows", [])]
        lines.append(f"| {r['name']} | {r['reference']['width']}×{r['reference']['height']} | {li['spp']} | "
                     f"{li['relMSE']:.3e} | {li['RMSE']:.3e} | {d} | {verdict} | {li['nonfinite']} | {effs} | "
                     f"{statistics.median(loads):.1f} |")
    lines += speed_table(results, args)
    if failures:
        lines += ["", "Scenes that could not be processed:", ""]
        lines += [f"- `{s}`: {e}" for s, e in failures]
    lines += ["", "†: Mitsuba's reference is shown to be wrong for this scene (evidence in "
              "`WRONG_REFERENCES` of tests/all_scenes_vs_mitsuba.rs, which asserts the disagreement "
              "persists): mixed-scales against Lambert's closed form for a disk light, media-dense "
              "against a single-scattering quadrature at two scales (Mitsuba's ray offset)."]
    lines += ["", "(py): Mitsuba renders this scene's BSDFs through the Python plugins of "
              "validation/mitsuba_plugins.py, so its time is not Mitsuba's native speed. "
              "—: no common schedule point with spp ≥ 4 (the Mitsuba schedule was cut by --time-cap).",
              "", "`load` is the median 1-minute load average during the scene's timed renders "
              f"(the machine has {os.cpu_count()} cores).", ""]
    for r in results:
        n = r["name"]
        lines += [f"## {n}", "", f"`{r['scene']}`, reference: Mitsuba {r['reference']['mitsuba_version']} "
                  f"{r['reference']['variant']}, {r['reference']['spp']} spp, defines {r['reference']['defines'] or '{}'}.", "",
                  "| luz (mean of 8 renders) | Mitsuba reference | per-pixel relMSE |", "|---|---|---|",
                  f"| ![]({n}/luz.png) | ![]({n}/mitsuba.png) | ![]({n}/error.png) |", "",
                  f"![]({n}/convergence.png)", "",
                  "| renderer | spp | seconds | relMSE | efficiency |", "|---|---|---|---|---|"]
        curves = {"luz": r["luz"]["rows"]}
        curves.update({f"Mitsuba {v}": r["mitsuba"][v].get("rows", []) for v in args.variants})
        for name_, rows_ in curves.items():
            for row in rows_:
                if row["spp"] in (1, 4, 16, 64, 256, 1024) or row is rows_[-1]:
                    lines.append(f"| {name_} | {row['spp']} | {row['seconds']:.3f} | {row['relMSE']:.3e} | "
                                 f"{fmt(row['efficiency'])} |")
        lines.append("")
    (out / "README.md").write_text("\n".join(lines) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="*", help="only scenes whose path contains one of these substrings")
    ap.add_argument("--spp-max", type=int, default=256, help="largest spp of the schedules (default 256)")
    ap.add_argument("--variants", default="scalar_rgb,llvm_ad_rgb",
                    help="Mitsuba variants to time, comma-separated, or '' for none")
    ap.add_argument("--time-cap", type=float, default=0.0,
                    help="end a Mitsuba schedule after a render longer than half of this (seconds)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="paired rounds at spp-max per repeated variant: one luz render, then one Mitsuba "
                         "render, each with its own seed (default 5; 0: none)")
    ap.add_argument("--repeat-variants", default="llvm_ad_rgb",
                    help="variants the paired rounds compare with, comma-separated (default llvm_ad_rgb)")
    ap.add_argument("--ref-spp", type=int, default=1024, help="spp of new references (default 1024)")
    ap.add_argument("--ref-passes", type=int, default=16, help="passes of new references (default 16)")
    ap.add_argument("--existing-only", action="store_true",
                    help="only scenes that already have a reference (others are listed, not rendered)")
    ap.add_argument("--out", type=Path, default=HERE / "report")
    ap.add_argument("--profile", default="pgo",
                    help="luz binary timed: pgo (default: the dist profile with profile-guided "
                         "optimization, validation/pgo.py, what a user renders with), or a cargo "
                         "profile (dist, release)")
    args = ap.parse_args(argv)
    args.variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    args.repeat_variants = [v.strip() for v in args.repeat_variants.split(",") if v.strip()]
    if args.spp_max < LUZ_PASSES:
        ap.error(f"--spp-max must be at least {LUZ_PASSES}")

    t0 = time.perf_counter()
    global LUZ
    from pgo import luz_binary
    LUZ = luz_binary(args.profile)
    from mitsuba_common import referenced_files
    all_xml = sorted((ROOT / "scenes").rglob("*.xml"))
    # Fragments that other scenes <include> are not scenes of their own.
    included = {q for p in all_xml for q in referenced_files(p) if q.suffix == ".xml"}
    scenes = [p.relative_to(ROOT).as_posix() for p in all_xml if p.resolve() not in included]
    if args.scenes:
        scenes = [s for s in scenes if any(k in s for k in args.scenes)]
    if args.existing_only:
        skipped = [s for s in scenes if find_reference(s)[0] is None]
        for s in skipped:
            print(f"{s}: no reference, skipped (--existing-only)")
        scenes = [s for s in scenes if s not in skipped]
    if not scenes:
        raise SystemExit("report.py: no scene matches")
    args.out.mkdir(parents=True, exist_ok=True)
    results, failures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for s in scenes:
            try:
                results.append(process(s, args, tmp))
            except Exception as e:  # one broken scene must not lose the others' results
                print(f"  FAILED: {e}", flush=True)
                failures.append((s, str(e).replace("\n", " ")[:300]))
    wall = time.perf_counter() - t0
    summary = {"generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "cpu_count": os.cpu_count(),
               "spp_max": args.spp_max, "variants": args.variants, "wall_s": round(wall, 1),
               "scenes": results, "failures": failures}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    with open(args.out / "summary.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scene", "width", "height", "luz_spp", "relMSE", "RMSE", "bias_passed", "bias_tests",
                    "bias_min_p", "nonfinite"] + [f"eff_luz_over_{v}" for v in args.variants]
                   + [f"paired_eff_luz_over_{v}" for v in args.variants]
                   + [f"paired_eff_conv_luz_over_{v}" for v in args.variants] + ["ref_relMSE_floor"])
        for r in results:
            li = r["luz_images"]
            w.writerow([r["name"], r["reference"]["width"], r["reference"]["height"], li["spp"], li["relMSE"],
                        li["RMSE"], r["bias"]["passed"], r["bias"]["tests"], r["bias"]["min_p"], li["nonfinite"]]
                       + [r["efficiency"][v]["luz_over_mitsuba_median"] for v in args.variants]
                       + [(r["efficiency"][v].get("paired") or {}).get("efficiency") for v in args.variants]
                       + [(r["efficiency"][v].get("paired") or {}).get("efficiency_conv") for v in args.variants]
                       + [r["reference"].get("relMSE_floor")])
    write_readme(args.out, results, args, wall, failures)
    print(f"wrote {args.out}/README.md ({len(results)} scenes, {len(failures)} failed) in {wall / 60:.1f} min")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    sys.exit(main())
