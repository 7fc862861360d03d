#!/usr/bin/env bash
# make test-sundials7: build ffplan::verify and its ctest suites against SUNDIALS 7 and run them.
# Debian 12 ships SUNDIALS 6.4.1 only (no bookworm-backports build), so SUNDIALS 7 comes from PyPI: the official
# sundials4py wheel (7.9.0) ships the SUNDIALS headers and one Python extension with the SUNDIALS libraries
# (CVODES, N_Vector serial, SUNNonlinSol fixed point, ...) linked in and their C symbols exported. The wheel is for
# CPython >= 3.12 (abi3); we never import it: the C API is linked directly, with libpython3.11 supplying the Python
# data symbols the extension refers to (its Python functions are never called). The wheel has CVODES, not CVODE
# (same CVode* API, a superset): a one-line cvode/cvode.h shim includes cvodes/cvodes.h.
# ffplan finds SUNDIALS through its CMake package: a small SUNDIALSConfig.cmake is written for the prefix.
# A compatibility check of the SUNDIALS 7 API, not a supported way to ship ffplan::verify. Nothing here runs at
# CMake configure time; pip downloads the wheel (cached in $SUNDIALS7_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
VERSION=${SUNDIALS7_VERSION:-7.9.0}
DIR=${SUNDIALS7_DIR:-build-sundials7-prefix}
BUILD=${SUNDIALS7_BUILD:-build-sundials7}
JOBS=${JOBS:-2}
PY=${PYTHON:-python3}
PYLIB=$($PY -c 'import sysconfig; print(sysconfig.get_config_var("LIBDIR") + "/" + sysconfig.get_config_var("LDLIBRARY"))')
if [ ! -f "$DIR/lib/libsundials4py_core.so" ]; then
  rm -rf "$DIR" && mkdir -p "$DIR/wheel" "$DIR/include/cvode" "$DIR/lib"
  $PY -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --platform manylinux_2_28_x86_64 \
    "sundials4py==$VERSION" -d "$DIR/wheel"
  $PY -m zipfile -e "$DIR"/wheel/sundials4py-*.whl "$DIR/wheel/x"
  cp -r "$DIR"/wheel/x/include/. "$DIR/include/"
  cp "$DIR"/wheel/x/sundials4py.abi3.so "$DIR/lib/libsundials4py_core.so"
  printf '%s\n' '// The sundials4py wheel ships CVODES (a superset of CVODE, same CVode* API), not CVODE.' '#pragma once' \
    '#include <cvodes/cvodes.h>' > "$DIR/include/cvode/cvode.h"
  rm -rf "$DIR/wheel/x"
fi
grep -q "SUNDIALS_VERSION \"$VERSION\"" "$DIR/include/sundials/sundials_config.h"
PREFIX=$(cd "$DIR" && pwd)
# A SUNDIALS CMake package for that prefix (ffplan finds SUNDIALS only through its CMake package): SUNDIALS::core,
# ::cvode and ::nvecserial, all the one library of the wheel.
mkdir -p "$PREFIX/lib/cmake/sundials"
cat > "$PREFIX/lib/cmake/sundials/SUNDIALSConfigVersion.cmake" <<CMAKE
set(PACKAGE_VERSION $VERSION)
if(PACKAGE_FIND_VERSION VERSION_GREATER PACKAGE_VERSION)
  set(PACKAGE_VERSION_COMPATIBLE FALSE)
else()
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
endif()
CMAKE
cat > "$PREFIX/lib/cmake/sundials/SUNDIALSConfig.cmake" <<CMAKE
# SUNDIALS $VERSION from the sundials4py wheel (tools/sundials7_check.sh): one library for every component.
set(SUNDIALS_VERSION $VERSION)
if(NOT TARGET SUNDIALS::core)
  add_library(SUNDIALS::core SHARED IMPORTED)
  set_target_properties(SUNDIALS::core PROPERTIES
    IMPORTED_LOCATION "$PREFIX/lib/libsundials4py_core.so" IMPORTED_NO_SONAME TRUE
    INTERFACE_INCLUDE_DIRECTORIES "$PREFIX/include"
    INTERFACE_LINK_LIBRARIES "$PYLIB"
    INTERFACE_LINK_OPTIONS "-Wl,--allow-shlib-undefined;-Wl,-rpath,$PREFIX/lib")
  foreach(_c cvode nvecserial)
    add_library(SUNDIALS::\${_c} INTERFACE IMPORTED)
    set_target_properties(SUNDIALS::\${_c} PROPERTIES INTERFACE_LINK_LIBRARIES SUNDIALS::core)
  endforeach()
endif()
foreach(_c \${SUNDIALS_FIND_COMPONENTS})
  set(SUNDIALS_\${_c}_FOUND TRUE)
endforeach()
CMAKE
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFFPLAN_BUILD_EXAMPLES=OFF \
  "-DSUNDIALS_DIR=$PREFIX/lib/cmake/sundials"
# Every suite that links ffplan::verify (declared VERIFY in tests/CMakeLists.txt).
TESTS=$(sed -n 's/^ *ffplan_add_test(\([a-z_0-9]*\) VERIFY.*/\1/p' tests/CMakeLists.txt | tr '\n' ' ')
test -n "$TESTS"
cmake --build "$BUILD" -j "$JOBS" --target $TESTS
# The suites must use the SUNDIALS 7 headers and library, not Debian's 6.4.1 (also in the default include path).
test "$(printf '#include <sundials/sundials_config.h>\nSUNDIALS_VERSION_MAJOR\n' | ${CXX:-c++} -E -P -isystem "$PREFIX/include" -x c++ - | tail -n 1)" = 7
for t in $TESTS; do
  libs=$(ldd "$BUILD/tests/$t")
  case "$libs" in *libsundials_cvode*) echo "FAILED: $t links Debian's SUNDIALS 6" >&2; exit 1 ;; esac
  case "$libs" in *libsundials4py_core*) ;; *) echo "FAILED: $t does not link SUNDIALS 7" >&2; exit 1 ;; esac
done
echo "SUNDIALS $VERSION (sundials4py wheel): headers and library in use"
cd "$BUILD" && ctest --output-on-failure -j "$JOBS" -R "^($(echo $TESTS | tr ' ' '|'))\$"
