"""Build luz's shipped binary with profile-guided optimization (PGO): `target/pgo/luz`.

Usage:
    validation/.venv/bin/python validation/pgo.py [--train SCENES...] [--spp 8]

Three steps, each a plain cargo/rustc feature (the rustc book, "Profile-guided Optimization"):
1. build the `dist` profile (fat LTO, one codegen unit) instrumented, `-Cprofile-generate`,
   into `target/pgo-gen`;
2. render the training scenes with it (default: every scene under `scenes/`, at --spp, both
   cores), which writes the branch and call counts of each run, and merge them with the
   toolchain's own `llvm-profdata` (the `llvm-tools` rustup component, installed if missing:
   a profile must come from the LLVM that rustc is built on);
3. build `dist` again with `-Cprofile-use`, into `target/pgo-use`, and copy the binary to
   `target/pgo/luz`.

PGO changes only code layout, inlining and branch order, never the arithmetic: the images are
bit-identical to the `release` and `dist` binaries' (checked here against `release` on the
Cornell box before the binary is kept). The rustflags of `.cargo/config.toml` are passed on, since RUSTFLAGS replaces them.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = ROOT / "target" / "pgo" / "luz"


def config_rustflags():
    """The `[build] rustflags` of the workspace's `.cargo/config.toml`, as one string."""
    cfg = tomllib.loads((ROOT / ".cargo" / "config.toml").read_text())
    return " ".join(cfg.get("build", {}).get("rustflags", []))


def llvm_profdata():
    """The `llvm-profdata` of the active toolchain, installing `llvm-tools` if it is missing."""
    sysroot = subprocess.run(["rustc", "--print", "sysroot"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
    host = next(line.split(": ", 1)[1] for line in subprocess.run(
        ["rustc", "-vV"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.splitlines()
        if line.startswith("host: "))
    tool = Path(sysroot) / "lib" / "rustlib" / host / "bin" / "llvm-profdata"
    if not tool.exists():
        print("pgo.py: installing the llvm-tools component (rustup component add llvm-tools)", flush=True)
        r = subprocess.run(["rustup", "component", "add", "llvm-tools"], cwd=ROOT)
        if r.returncode != 0 or not tool.exists():
            raise SystemExit(f"pgo.py: no llvm-profdata at {tool}; install it with "
                             "`rustup component add llvm-tools` and run again")
    return tool


def build(flags, target_dir):
    env = dict(os.environ, RUSTFLAGS=flags)
    subprocess.run(["cargo", "build", "--profile", "dist", "-q", "-p", "luz-cli",
                    "--target-dir", str(target_dir)], cwd=ROOT, env=env, check=True)
    return target_dir / "dist" / "luz"


def training_scenes():
    """Every scene under `scenes/` except the fragments other scenes include (the files of a
    directory named after a scene beside it, as `features/include-spectrum/`)."""
    return [p for p in sorted((ROOT / "scenes").rglob("*.xml"))
            if not p.parent.with_suffix(".xml").exists()]


def exr_pixels(path):
    """A single-part EXR's header attributes (name → bytes, without luz's `render_seconds`,
    which differs from run to run) and its chunks by tile or scanline coordinates (they are
    written in the order their compression finishes, not in a fixed one)."""
    data = path.read_bytes()
    pos, attrs = 8, {}  # after the magic number and version
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        size = int.from_bytes(data[type_end + 1:type_end + 5], "little")
        attrs[data[pos:name_end]] = data[type_end + 5:type_end + 5 + size]
        pos = type_end + 5 + size
    attrs.pop(b"luz:render_seconds", None)
    count = int.from_bytes(attrs[b"chunkCount"], "little")
    # Each chunk: its coordinates (tile x, y, level x, y; or the first scanline), the size of
    # its data, the data (OpenEXR file layout, "Chunk Layout").
    coords = 16 if b"tiles" in attrs else 4
    pos += 1 + 8 * count
    chunks = {}
    for _ in range(count):
        key = data[pos:pos + coords]
        size = int.from_bytes(data[pos + coords:pos + coords + 4], "little")
        chunks[key] = data[pos + coords + 4:pos + coords + 4 + size]
        pos += coords + 4 + size
    return attrs, chunks


def same_image(a, b, scene, tmp, spp=2):
    """Whether binaries a and b render `scene` at `spp` to the same EXR (pixels and metadata but
    the render time)."""
    outs = []
    for i, binary in enumerate((a, b)):
        o = Path(tmp) / f"check{i}.exr"
        subprocess.run([str(binary), "render", str(scene), "--spp", str(spp), "-o", str(o), "-q"],
                       check=True, capture_output=True)
        outs.append(exr_pixels(o))
    return outs[0] == outs[1]


def luz_binary(profile):
    """Builds the luz binary of `profile` and returns its path: a cargo profile (`dist`,
    `release`), or `pgo` for the PGO build of `dist` made by this script."""
    if profile == "pgo":
        main([])
        return OUT
    subprocess.run(["cargo", "build", "--profile", profile, "-q", "-p", "luz-cli"], cwd=ROOT, check=True)
    return ROOT / "target" / profile / "luz"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train", nargs="*", type=Path, help="training scenes (default: all of scenes/)")
    ap.add_argument("--spp", type=int, default=8, help="samples per pixel of each training render")
    args = ap.parse_args(argv)
    profdata_tool = llvm_profdata()
    base = config_rustflags()
    scenes = args.train or training_scenes()
    with tempfile.TemporaryDirectory() as tmp:
        # A fixed directory for the counts, so that the instrumented build's flags stay the same
        # and cargo reuses it while the sources are unchanged.
        raw = ROOT / "target" / "pgo-gen" / "profraw"
        shutil.rmtree(raw, ignore_errors=True)
        print("pgo.py: instrumented build", flush=True)
        gen = build(f"{base} -Cprofile-generate={raw}", ROOT / "target" / "pgo-gen")
        for s in scenes:
            r = subprocess.run([str(gen), "render", str(s), "--spp", str(args.spp), "-o",
                                str(Path(tmp) / "train.exr"), "-q"], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"pgo.py: training render of {s} failed:\n{r.stderr}")
        print(f"pgo.py: trained on {len(scenes)} scenes at {args.spp} spp", flush=True)
        # A fixed path too: rustc tracks the profile's contents in its dep-info, so a new
        # profile rebuilds and an unchanged one (with unchanged sources) does not.
        merged = ROOT / "target" / "pgo-use" / "luz.profdata"
        merged.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([str(profdata_tool), "merge", "-o", str(merged), *map(str, raw.glob("*.profraw"))],
                       check=True)
        print("pgo.py: optimized build", flush=True)
        use = build(f"{base} -Cprofile-use={merged}", ROOT / "target" / "pgo-use")
        print(f"pgo.py: checking {use} against the release binary", flush=True)
        # The same arithmetic as the test build (Rust neither reassociates nor contracts float
        # operations, whatever the inlining): identical pixels, else keep nothing.
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-cli"], cwd=ROOT, check=True)
        if not same_image(use, ROOT / "target" / "release" / "luz", ROOT / "scenes" / "cornell-box.xml", tmp):
            raise SystemExit("pgo.py: the PGO binary's Cornell box differs from the release binary's")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = OUT.with_suffix(".tmp")
    shutil.copy2(use, tmp_out)
    os.replace(tmp_out, OUT)
    print(f"pgo.py: {OUT}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
