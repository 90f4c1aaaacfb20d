#!/usr/bin/env bash
# The Python package's tests, as .ci/run runs them: a fresh venv (under target/, git-ignored)
# with numpy and pytest from PyPI, the package installed exactly as the README says
# (`pip install ./crates/luz-py`, which builds it with maturin in pip's isolated build
# environment), the Rust binaries the tests compare against, then pytest.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
VENV=${LUZ_PY_VENV:-$ROOT/target/luz-py-venv}

python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q "numpy>=1.21" "pytest>=7"
"$VENV/bin/python" -m pip install -q ./crates/luz-py

cargo build --release -q -p luz-cli -p luz-validate --example bsdf_values

cd "$ROOT/crates/luz-py"
"$VENV/bin/python" -m pytest -q -p no:cacheprovider tests
# The bench's statistics (validation/report.py's reference-floor correction), numpy only.
"$VENV/bin/python" -m pytest -q -p no:cacheprovider "$ROOT/validation/test_report.py"
