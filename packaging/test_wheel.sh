#!/usr/bin/env bash
# make test-wheel: the wheel from `make dist`, installed into a fresh venv, on a machine without SUNDIALS.
# In a private mount namespace (unshare -m, as root) every libsundials* file of the system is covered by an
# empty file, so nothing can load the system's CVODE. There it checks
#   - that the hiding works: the system's libsundials_cvode cannot be loaded, and an unrepaired wheel that
#     needs it (the system's SUNDIALS linked shared) fails to import;
#   - that the repaired wheel imports, from the venv (not the source tree), with its own CVODE: linked in
#     statically (no libsundials mapped at all) or bundled by auditwheel (loaded from ffplan.libs/ only);
#   - the Python test suite (tests/python) against the installed package: pytest runs from an empty
#     temporary directory, with python/ nowhere on sys.path and no cache written into the source tree.
# Usage: packaging/test_wheel.sh [WORK_DIR]   (default build-dist, as for packaging/dist.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
WORK=$(realpath -m "${1:-build-dist}")
PYTHON=${PYTHON:-python3}
wheel=$(ls "$SRC"/dist/ffplan-*manylinux*.whl)
raw=$(ls "$WORK"/raw/ffplan-*.whl)
LIBDIR=/usr/lib/x86_64-linux-gnu

if [ "$(id -u)" != 0 ] || ! command -v unshare >/dev/null; then
  echo "test-wheel needs root and unshare (a private mount namespace hides the system's SUNDIALS)" >&2
  exit 1
fi

start=$(date +%s)
venv=$WORK/venv-wheel
rm -rf "$venv" "$WORK/raw-site"
"$PYTHON" -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check "$wheel[all,test]"
"$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps --target "$WORK/raw-site" "$raw"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# CVODE linked in statically (tools/sundials_build.sh) or as shared libraries for auditwheel to bundle?
if readelf -d "$WORK"/raw-site/ffplan/_core*.so | grep -q 'NEEDED.*libsundials'; then CVODE=bundled; else CVODE=static; fi
echo "the wheel's CVODE: $CVODE"
export SRC WORK LIBDIR venv tmp CVODE
unshare -m -- bash -euo pipefail -c '
  n=0
  for f in $(find "$LIBDIR"/ -maxdepth 1 -name "libsundials*" -type f); do mount --bind /dev/null "$f"; n=$((n + 1)); done
  echo "hid $n SUNDIALS files under $LIBDIR (bind-mounted /dev/null over each)"
  cd "$tmp"
  export PYTHONNOUSERSITE=1 MPLBACKEND=Agg
  unset PYTHONPATH
  if "$venv/bin/python" -c "import ctypes; ctypes.CDLL(\"libsundials_cvode.so.6\")" 2>/dev/null; then
    echo "FAIL: libsundials_cvode.so.6 loads: the system SUNDIALS is not hidden" >&2; exit 1
  fi
  if [ "$CVODE" = bundled ]; then
    if out=$(PYTHONPATH="$WORK/raw-site" "$venv/bin/python" -c "import ffplan._core" 2>&1); then
      echo "FAIL: the unrepaired wheel imports: the system SUNDIALS is not hidden" >&2; exit 1
    fi
    echo "unrepaired wheel, as expected: $(echo "$out" | tail -n 1)"
  fi
  "$venv/bin/python" - <<PY
import os, sys, ffplan, ffplan._core as core
venv = os.path.realpath(os.environ["venv"])
for m in (ffplan, core):
    f = os.path.realpath(m.__file__)
    assert f.startswith(venv + os.sep), f"{m.__name__} imported from {f}, not from the venv {venv}"
assert not any(os.path.realpath(p or ".") == os.path.realpath(os.path.join(os.environ["SRC"], "python")) for p in sys.path)
libs = sorted(l.split()[-1] for l in open("/proc/self/maps") if "libsundials" in l)
if os.environ["CVODE"] == "static":
    assert not libs, libs
    assert ffplan.Verifier(ffplan.SystemParams.paper_example()).verify(ffplan.plan(ffplan.SystemParams.paper_example(),
        [0.1745, 0.698, 0.785], [-0.785, 1.047, 1.222], 10.0, 1.0)).max_error < 1e-8
else:
    assert libs and all("ffplan.libs" in l for l in libs), libs
from importlib import metadata
dist = metadata.distribution("ffplan")
assert dist.version == ffplan.__version__, (dist.version, ffplan.__version__)  # metadata vs version.hpp
lic = sorted(str(f) for f in dist.files if "/licenses/" in str(f))
assert any(f.endswith("/LICENSE") for f in lic) and any("SUNDIALS" in f for f in lic), lic
print("repaired wheel: ffplan", ffplan.__version__, "from", os.path.dirname(ffplan.__file__))
print("licence files:", *(f.split("/licenses/", 1)[1] for f in lic))
print("CVODE:", *(sorted(set(os.path.basename(l) for l in libs)) or ["linked into ffplan._core"]))
PY
  "$venv/bin/python" -m pytest -q -p no:cacheprovider --rootdir "$SRC/tests/python" "$SRC/tests/python"
'
echo "test-wheel: $(( $(date +%s) - start )) s"
