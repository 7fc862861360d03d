#!/usr/bin/env bash
# make docs: the API reference as HTML in OUT (default build-docs):
#   OUT/cpp/     C++ (Doxygen over include/ffplan, docs/Doxyfile); warnings fail the build (FAIL_ON_WARNINGS),
#                listed in OUT/doxygen-warnings.txt
#   OUT/python/  Python (Sphinx autodoc/autosummary of the installed ffplan: the wheel from make dist, in a
#                docs venv; docs/python), with the derivation pages (docs/*.md, docs/derivations) and the
#                README's equation table; warnings fail the build (-W --keep-going), listed in
#                OUT/sphinx-warnings.txt
# then checks the index pages and the page of ffplan.plan in headless Chromium (docs/check_pages.py).
# FFPLAN_DOCS_PYTHONPATH=dir documents the ffplan found there instead of the wheel (quick iteration).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$(realpath -m "${1:-build-docs}")
PYTHON=${PYTHON:-python3}
PIP="-q --disable-pip-version-check"
version=$(sed -n 's/^#define FFPLAN_VERSION_STRING "\(.*\)"/\1/p' include/ffplan/version.hpp)
rm -rf "$OUT/cpp" "$OUT/python" "$OUT/python-src" "$OUT/screens"
mkdir -p "$OUT"

status=0
FFPLAN_DOCS_OUT=$OUT FFPLAN_VERSION=$version doxygen docs/Doxyfile || status=1
n_dox=$(grep -c . "$OUT/doxygen-warnings.txt" || true)
[ "$n_dox" = 0 ] || sed 's/^/  doxygen: /' "$OUT/doxygen-warnings.txt" >&2

venv=$OUT/venv
if [ ! -x "$venv/bin/python" ]; then "$PYTHON" -m venv "$venv"; fi
# shellcheck disable=SC2086
"$venv/bin/python" -m pip install $PIP "sphinx>=5" "myst-parser>=1" "numpydoc>=1.5"
if [ -n "${FFPLAN_DOCS_PYTHONPATH:-}" ]; then
  "$venv/bin/python" -m pip install $PIP numpy
  export PYTHONPATH=$FFPLAN_DOCS_PYTHONPATH
else
  wheel=$(ls dist/ffplan-*manylinux*.whl)
  # the freshly built wheel replaces any older build of the same version; then its dependencies
  "$venv/bin/python" -m pip install $PIP --force-reinstall --no-deps "$wheel"
  "$venv/bin/python" -m pip install $PIP "$wheel"
fi
cp -r docs/python "$OUT/python-src"   # Sphinx writes api.rst, the pages and generated/ beside its sources
(cd "$OUT" && FFPLAN_REPO=$OLDPWD "$venv/bin/python" -m sphinx -b html -q -n -W --keep-going \
  -w "$OUT/sphinx-warnings.txt" "$OUT/python-src" "$OUT/python") || status=1
n_sph=$(grep -c "WARNING\|ERROR" "$OUT/sphinx-warnings.txt" || true)

"$venv/bin/python" docs/check_pages.py "$OUT" \
  "cpp/index.html=ffplan C++ API" "cpp/files.html=planner.hpp" \
  "python/index.html=ffplan Python API" "python/generated/ffplan.plan.html=ffplan.plan" \
  "python/equations.html=Eqs. 28-30" "python/theory.html=Paths apart from timing" || status=1

echo "docs: C++ $OUT/cpp/index.html ($n_dox Doxygen warnings), Python $OUT/python/index.html ($n_sph Sphinx warnings)"
exit $status
