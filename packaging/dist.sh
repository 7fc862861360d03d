#!/usr/bin/env bash
# make dist: an sdist and a self-contained manylinux wheel of ffplan in dist/.
#   1. `python -m build` makes the sdist, then the wheel from that sdist (so the sdist is known to build),
#      in an isolated environment with pyproject.toml's build requirements (Eigen: the system's, else
#      cmeel-eigen; SUNDIALS: the optimised static CVODE of tools/sundials_build.sh when SUNDIALS_OPT_PKG names
#      its CMake package, else the system's).
#   2. `auditwheel repair` gives the wheel the manylinux tag it qualifies for and, where SUNDIALS was the
#      system's shared libraries, copies them into the wheel (ffplan.libs/); `auditwheel show` prints the result.
# Usage: packaging/dist.sh [WORK_DIR]   (WORK_DIR: tools venv and the unrepaired wheel; default build-dist)
set -euo pipefail
cd "$(dirname "$0")/.."
WORK=${1:-build-dist}
PYTHON=${PYTHON:-python3}
TOOLS=$WORK/tools
if [ ! -x "$TOOLS/bin/python" ]; then "$PYTHON" -m venv "$TOOLS"; fi
"$TOOLS/bin/python" -m pip install -q --disable-pip-version-check build auditwheel patchelf
export PATH="$PWD/$TOOLS/bin:$PATH"  # auditwheel runs patchelf from PATH

rm -rf "$WORK/raw" dist && mkdir -p "$WORK/raw" dist
start=$(date +%s)
opt=()
if [ -n "${SUNDIALS_OPT_PKG:-}" ] && [ -d "$SUNDIALS_OPT_PKG" ]; then
  opt=(-C "cmake.define.SUNDIALS_DIR=$SUNDIALS_OPT_PKG")
  echo "SUNDIALS: the optimised static CVODE in $SUNDIALS_OPT_PKG"
else
  echo "SUNDIALS: the system's shared libraries (auditwheel bundles them)"
fi
CMAKE_BUILD_PARALLEL_LEVEL=${JOBS:-2} nice -n 10 "$TOOLS/bin/python" -m build "${opt[@]}" --outdir "$WORK/raw" .
mid=$(date +%s)
mv "$WORK"/raw/ffplan-*.tar.gz dist/
raw=$(ls "$WORK"/raw/ffplan-*.whl)
"$TOOLS/bin/auditwheel" repair --wheel-dir dist "$raw"
wheel=$(ls dist/ffplan-*manylinux*.whl)
echo
"$TOOLS/bin/auditwheel" show "$wheel"
echo
echo "sdist + wheel built in $((mid - start)) s; dist/:"
ls -l dist/
