"""Shared helpers for luz's Mitsuba 3 validation scripts.

Import from a script living in validation/ (the directory is on sys.path when the
script is run directly):

    from mitsuba_common import setup_variant, available_variants, scene_hash, read_exr, write_exr

    setup_variant("llvm_ad_rgb")       # True/False; sets DRJIT_LIBLLVM_PATH itself
    available_variants()               # ["scalar_rgb", "llvm_ad_rgb"] when LLVM works
    scene_hash("scenes/cornell-box.xml")
    img = read_exr("validation/references/cornell-box.exr")   # HxWx3 float32
    write_exr("/tmp/out.exr", img)

Mitsuba's LLVM variants need libLLVM at run time. If DRJIT_LIBLLVM_PATH is not
already set, setup_variant() looks the library up with `ldconfig -p`, preferring
libLLVM.so.19 (what validation/setup.sh installs). All paths are plain strings or
pathlib.Path objects.
"""

import hashlib
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import mitsuba as mi

REPO_ROOT = Path(__file__).resolve().parent.parent
"""The luz repository root (the parent of validation/)."""

LLVM_VARIANT = "llvm_ad_rgb"
SCALAR_VARIANT = "scalar_rgb"


def find_libllvm():
    """Return the path of a libLLVM shared library found via ldconfig, or None.

    libLLVM.so.19* is preferred; otherwise the highest-versioned libLLVM found.
    """
    try:
        out = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, check=False).stdout
    except OSError:
        out = ""
    found = []
    for line in out.splitlines():
        m = re.match(r"\s*(libLLVM[^\s]*\.so[^\s]*)\s.*=>\s*(\S+)", line)
        if m and os.path.exists(m.group(2)):
            found.append((m.group(1), m.group(2)))
    if not found:
        return None

    def rank(item):
        name = item[0]
        nums = [int(n) for n in re.findall(r"\d+", name)]
        major = nums[0] if nums else 0
        return (major == 19, nums)

    return max(found, key=rank)[1]


def setup_variant(name):
    """Select the Mitsuba variant `name`; return True on success, False otherwise.

    For LLVM variants DRJIT_LIBLLVM_PATH is set from ldconfig when not already
    set. On failure the previously active variant (if any) is restored.
    """
    if name.startswith("llvm") and not os.environ.get("DRJIT_LIBLLVM_PATH"):
        lib = find_libllvm()
        if lib:
            os.environ["DRJIT_LIBLLVM_PATH"] = lib
    previous = mi.variant()
    try:
        mi.set_variant(name)
        if name.startswith("llvm"):
            # Make sure the JIT backend actually runs, not just that the module imports.
            import drjit as dr
            x = mi.Float(1.0) + 1.0
            dr.eval(x)
        return True
    except Exception:  # ImportError, RuntimeError, ... all mean "not usable here"
        if previous:
            try:
                mi.set_variant(previous)
            except Exception:
                pass
        return False


def available_variants():
    """Return the variants usable here: scalar_rgb, plus llvm_ad_rgb when it works.

    Leaves the last successfully set variant active.
    """
    variants = [SCALAR_VARIANT]
    if setup_variant(LLVM_VARIANT):
        variants.append(LLVM_VARIANT)
    else:
        setup_variant(SCALAR_VARIANT)
    return variants


def referenced_files(xml_path, _paths=(), _seen=None):
    """Return the files a scene uses: `value` of every <string name="filename">, the `filename`
    of every <include> and <spectrum>, and recursively what included files use.

    A name is resolved like Mitsuba resolves it: relative to the XML's directory, else in the
    folders of the scene's <path> elements; a file found nowhere is listed at the first place.
    Returned in document order (an included file's own files right after it), deduplicated.
    """
    xml_path = Path(xml_path).resolve()
    seen = set() if _seen is None else _seen
    seen.add(xml_path)
    root = ET.parse(xml_path).getroot()
    base = xml_path.parent
    paths = list(_paths) + [(base / el.get("value")).resolve()
                            for el in root.iter("path") if el.get("value") is not None]
    files = []

    def resolve(name):
        for d in [base] + paths:
            p = (d / name).resolve()
            if p.exists():
                return p
        return (base / name).resolve()

    for el in root.iter():
        if el.tag == "string" and el.get("name") == "filename":
            name = el.get("value")
        elif el.tag in ("include", "spectrum"):
            name = el.get("filename")
        else:
            name = None
        if name is None:
            continue
        p = resolve(name)
        if p not in files:
            files.append(p)
        if el.tag == "include" and p.is_file() and p not in seen:
            for q in referenced_files(p, paths, seen):
                if q not in files:
                    files.append(q)
    return files


PLUGINS_PY = Path(__file__).resolve().parent / "mitsuba_plugins.py"
"""luz's models that Mitsuba renders through Python plugins (validation/mitsuba_plugins.py)."""


def plugin_names():
    """The BSDF types mitsuba_plugins.py defines (its NAMES tuple), read from the file's text so
    that hashing a scene does not need the plugins' Dr.Jit code to import."""
    m = re.search(r"^NAMES\s*=\s*\(([^)]*)\)", PLUGINS_PY.read_text(), re.MULTILINE)
    return re.findall(r'"([^"]+)"', m.group(1)) if m else []


def uses_plugins(xml_path):
    """Whether the scene (or a file it includes) has a <bsdf> whose type Mitsuba gets from
    mitsuba_plugins.py."""
    names = set(plugin_names())
    xmls = [Path(xml_path)] + [p for p in referenced_files(xml_path)
                               if p.suffix == ".xml" and p.is_file()]
    return any(el.get("type") in names
               for x in xmls for el in ET.parse(x).getroot().iter("bsdf"))


def scene_hash(xml_path):
    """sha256 (hex) of the scene XML bytes plus the bytes of every file it references.

    Only content and the reference strings (part of the XML) enter the hash, so a
    scene directory can be moved without changing its hash. A missing referenced
    file is hashed as a marker, so the hash changes once it appears. A scene that uses
    one of the Python plugins (phong, blinn, ward, cooktorrance) also hashes
    mitsuba_plugins.py: Mitsuba renders it with that code, so editing the plugins makes
    its reference stale. luz_validate::scene_hash (Rust) computes the same digest.
    """
    xml_path = Path(xml_path)
    h = hashlib.sha256()
    h.update(xml_path.read_bytes())
    for p in referenced_files(xml_path):
        h.update(b"\0file\0")
        if p.is_file():
            h.update(p.read_bytes())
        else:
            h.update(b"\0missing\0")
    if uses_plugins(xml_path):
        h.update(b"\0plugins\0")
        h.update(PLUGINS_PY.read_bytes())
    return h.hexdigest()


def _ensure_variant():
    """mi.Bitmap needs some variant to be active; pick scalar_rgb if none is."""
    if mi.variant() is None:
        mi.set_variant(SCALAR_VARIANT)


def read_exr(path):
    """Read an EXR (or any Mitsuba-readable image) as an HxWx3 float32 RGB array."""
    _ensure_variant()
    bmp = mi.Bitmap(str(path))
    bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, srgb_gamma=False)
    return np.array(bmp, dtype=np.float32, copy=True)


def write_exr(path, array):
    """Write an HxWx3 array as a float32 RGB EXR (HxW is written as one channel Y)."""
    _ensure_variant()
    arr = np.ascontiguousarray(np.asarray(array, dtype=np.float32))
    if arr.ndim == 2:
        fmt = mi.Bitmap.PixelFormat.Y
    elif arr.ndim == 3 and arr.shape[2] == 3:
        fmt = mi.Bitmap.PixelFormat.RGB
    elif arr.ndim == 3 and arr.shape[2] == 1:
        fmt = mi.Bitmap.PixelFormat.Y
        arr = arr[:, :, 0].copy()
    else:
        raise ValueError(f"write_exr: expected HxWx3 (or HxW) array, got shape {arr.shape}")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    mi.Bitmap(arr, pixel_format=fmt).write(str(path))
