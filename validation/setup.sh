#!/usr/bin/env bash
# Creates validation/.venv with Mitsuba 3 (pinned) and the Python tools the validation scripts use.
# Installs Debian's libllvm19 when apt is available so Mitsuba's llvm_ad_rgb variant can run.
# Idempotent: a second run only checks.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
if ! ldconfig -p | grep -q 'libLLVM.so.19'; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19) >/dev/null 2>&1 \
      || echo "setup.sh: libllvm19 could not be installed; llvm_ad_rgb will be skipped" >&2
  fi
fi
echo "setup.sh: $("$venv/bin/python" -c 'import mitsuba; print("mitsuba", mitsuba.__version__)')"
