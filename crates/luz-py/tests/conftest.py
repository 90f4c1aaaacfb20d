"""Shared fixtures: the repository root and the Rust binaries the tests compare against.

crates/luz-py/ci.sh builds them (`target/release/luz` and the example
`target/release/examples/bsdf_values`) before it runs pytest; LUZ_BIN and LUZ_BSDF_VALUES
override their paths.
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _binary(env: str, default: pathlib.Path) -> pathlib.Path:
    path = pathlib.Path(os.environ.get(env, default))
    if not path.is_file():
        pytest.fail(
            f"{path} is missing: build it with `cargo build --release -p luz-cli` and "
            f"`cargo build --release -p luz-validate --example bsdf_values` (crates/luz-py/ci.sh does)"
        )
    return path


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def luz_bin() -> pathlib.Path:
    return _binary("LUZ_BIN", ROOT / "target/release/luz")


@pytest.fixture(scope="session")
def bsdf_values_bin() -> pathlib.Path:
    return _binary("LUZ_BSDF_VALUES", ROOT / "target/release/examples/bsdf_values")


def run(cmd, **kw) -> subprocess.CompletedProcess:
    """Runs a command, failing the test with its output if it exits non-zero."""
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if p.returncode != 0:
        pytest.fail(f"{cmd} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p
