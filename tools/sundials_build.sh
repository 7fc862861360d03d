#!/usr/bin/env bash
# An optimised, static SUNDIALS CVODE for ffplan's Python module and wheel (make venv, make dist).
#
# Debian 12's libsundials 6.4.1 is compiled without optimisation: its functions keep every argument and local on
# the stack (`objdump -d` of CVodeGetDky or N_VLinearSum shows it), which makes CVODE's own work in a step and its
# interpolation (CVodeGetDky) about 2x slower than they need be. The attitude check and the simulator spend most
# of their time there. This script builds the same release from Debian's own source tarball with -O2, static
# and position-independent, CVODE only (about 5 s), so that the Python module links it in. The arithmetic is
# IEEE double either way (x86-64 without FMA contraction): the results are the system library's, bit for bit.
# The C++ build and ctest keep using the system's SUNDIALS, as C++ users do.
#
# Usage: tools/sundials_build.sh [DIR]   (default build-sundials; installs into DIR/prefix)
# Network: deb.debian.org, once (the tarball is kept in DIR), never at CMake configure time. Where the tarball
# cannot be had, the script says so and exits 0 without a prefix: the Python build then uses the system's SUNDIALS.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-build-sundials}
VERSION=6.4.1
TARBALL=sundials_${VERSION}+dfsg1.orig.tar.xz
SHA256=c61157f1d4be06c704bea40cb131eb63ba2dada161989071604d0a0959cdf04a
URL=${SUNDIALS_SOURCE_URL:-http://deb.debian.org/debian/pool/main/s/sundials/$TARBALL}
PREFIX=$(realpath -m "$DIR/prefix")
JOBS=${JOBS:-2}

if [ -f "$PREFIX/.ffplan-built" ]; then exit 0; fi
mkdir -p "$DIR"
if [ ! -f "$DIR/$TARBALL" ]; then
  # Python's urllib, not curl or wget (a fresh Debian 12 has neither); http is fine: the SHA-256 is checked below.
  if ! python3 - "$URL" "$DIR/$TARBALL.part" <<'PY'
import sys, urllib.request
try:
    with urllib.request.urlopen(sys.argv[1], timeout=120) as r, open(sys.argv[2], "wb") as f:
        f.write(r.read())
except OSError as e:  # URLError, HTTPError, timeouts
    sys.exit(f"note: {sys.argv[1]} could not be downloaded ({e})")
PY
  then
    rm -f "$DIR/$TARBALL.part"
    echo "note: the Python module links the system's SUNDIALS (slower CVODE); to retry, delete $DIR/.stamp and run make again"
    exit 0
  fi
  mv "$DIR/$TARBALL.part" "$DIR/$TARBALL"
fi
if ! echo "$SHA256  $DIR/$TARBALL" | sha256sum -c --quiet -; then
  echo "error: $DIR/$TARBALL does not have the SHA-256 of Debian's SUNDIALS $VERSION source ($SHA256); delete it and retry" >&2
  exit 1
fi
rm -rf "$DIR/src" "$DIR/build" "$PREFIX"
# Python's tarfile (lzma), not tar: a fresh Debian 12 need not have xz.
python3 -c 'import sys, tarfile; tarfile.open(sys.argv[1]).extractall(sys.argv[2])' "$DIR/$TARBALL" "$DIR/src"
failed() {
  tail -n 30 "$DIR/build.log" >&2
  echo "error: building SUNDIALS $VERSION failed (log: $DIR/build.log)" >&2
  exit 1
}
off=""
for m in ARKODE CVODES IDA IDAS KINSOL; do off="$off -DBUILD_$m=OFF"; done
# shellcheck disable=SC2086
nice -n 10 cmake -S "$DIR/src/sundials-$VERSION" -B "$DIR/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" \
  -DCMAKE_INSTALL_PREFIX="$PREFIX" -DCMAKE_INSTALL_LIBDIR=lib -DBUILD_SHARED_LIBS=OFF -DBUILD_STATIC_LIBS=ON \
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON -DBUILD_CVODE=ON $off -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_INSTALL=OFF \
  -DBUILD_FORTRAN_MODULE_INTERFACE=OFF >"$DIR/build.log" 2>&1 || failed
nice -n 10 cmake --build "$DIR/build" -j "$JOBS" >>"$DIR/build.log" 2>&1 || failed
cmake --install "$DIR/build" >>"$DIR/build.log" 2>&1 || failed
rm -rf "$DIR/src" "$DIR/build"
touch "$PREFIX/.ffplan-built"
echo "SUNDIALS $VERSION (CVODE, -O2, static) in $PREFIX"
