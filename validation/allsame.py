#!/usr/bin/env python3
"""Whether two luz binaries render every scene in `scenes/` to the same pixels.

    validation/allsame.py OLD_BINARY NEW_BINARY [--spp 2] [--scenes a.xml b.xml …]

Each scene is rendered by both binaries at the same spp and seed, and the two EXR files are
compared chunk by chunk with every header attribute but the render time (`pgo.exr_pixels`). It
prints one line per scene that differs and a summary, and exits 1 if any differs. This is the
check behind "bit-identical" in ARCHITECTURE's performance tables: a change that claims to keep
every image must pass it. Standard library only (no venv)."""
import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pgo import same_image  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--spp", type=int, default=2)
    ap.add_argument("--scenes", nargs="*", help="scene files (default: every scenes/**/*.xml)")
    args = ap.parse_args()
    scenes = [Path(s) for s in args.scenes] if args.scenes else sorted(
        p for p in (ROOT / "scenes").rglob("*.xml") if "include-spectrum/" not in str(p))
    differ = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in scenes:
            if not same_image(args.old, args.new, s, tmp, spp=args.spp):
                differ.append(s)
                print(f"differs: {s.relative_to(ROOT) if s.is_absolute() else s}", flush=True)
    print(f"{len(scenes)} scenes at {args.spp} spp, {len(differ)} differ")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
