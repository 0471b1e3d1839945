#!/usr/bin/env bash
# Set up rwsdk on a fresh machine: a virtual environment in .venv with the pinned, tested
# dependency set (requirements.lock), then the core and every first-party plugin distribution
# installed editable, so the entry points that the registry reads are the real ones.
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}

# System packages, only when missing and possible: EGL / OSMesa for offscreen MuJoCo rendering,
# Chromium for the viewer's headless-browser test.
need=()
ldconfig -p 2>/dev/null | grep -q libOSMesa || need+=(libegl1 libosmesa6 libgl1)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
if [ ${#need[@]} -gt 0 ] && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null) \
    || echo "setup.sh: could not install ${need[*]}; rendering or the browser test will be skipped" >&2
fi

[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade "pip>=24"
.venv/bin/python -m pip install -q -r requirements.lock
# packages whose declared dependencies would break the pinned set are installed without them
if [ -s requirements-nodeps.lock ]; then
  .venv/bin/python -m pip install -q --no-deps -r requirements-nodeps.lock
fi
dists=(.)
for d in plugins/*/ embodiments/*/; do
  [ -f "$d/pyproject.toml" ] && dists+=("$d")
done
args=()
for d in "${dists[@]}"; do args+=(-e "$d"); done
.venv/bin/python -m pip install -q --no-deps "${args[@]}"
echo "setup.sh: ready ($(.venv/bin/rwsdk --version))" >&2
