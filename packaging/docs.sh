#!/usr/bin/env bash
# make docs: the API reference as HTML in OUT (default build-docs):
#   OUT/cpp/     C++ (Doxygen over include/ffplan, docs/Doxyfile); its warnings in OUT/doxygen-warnings.txt
#   OUT/python/  Python (Sphinx autodoc/autosummary of the installed ffplan: the wheel from make dist, in a
#                docs venv; docs/python); its warnings in OUT/sphinx-warnings.txt
# then checks the index pages and the page of ffplan.plan in headless Chromium (docs/check_pages.py).
# Fails when a build or the page check fails; with FFPLAN_DOCS_STRICT=1 also on any warning.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$(realpath -m "${1:-build-docs}")
PYTHON=${PYTHON:-python3}
wheel=$(ls dist/ffplan-*manylinux*.whl)
version=$(sed -n 's/^#define FFPLAN_VERSION_STRING "\(.*\)"/\1/p' include/ffplan/version.hpp)
rm -rf "$OUT/cpp" "$OUT/python" "$OUT/python-src" "$OUT/screens"
mkdir -p "$OUT"

FFPLAN_DOCS_OUT=$OUT FFPLAN_VERSION=$version doxygen docs/Doxyfile
n_dox=$(grep -c . "$OUT/doxygen-warnings.txt" || true)

venv=$OUT/venv
if [ ! -x "$venv/bin/python" ]; then "$PYTHON" -m venv "$venv"; fi
"$venv/bin/python" -m pip install -q --disable-pip-version-check "sphinx>=5"
# the freshly built wheel replaces any older build of the same version; then its dependencies
"$venv/bin/python" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps "$wheel"
"$venv/bin/python" -m pip install -q --disable-pip-version-check "$wheel"
cp -r docs/python "$OUT/python-src"   # Sphinx writes api.rst and generated/ beside its sources
(cd "$OUT" && "$venv/bin/python" -m sphinx -b html -q -n --keep-going -w "$OUT/sphinx-warnings.txt" \
  "$OUT/python-src" "$OUT/python")
n_sph=$(grep -c "WARNING" "$OUT/sphinx-warnings.txt" || true)

"$venv/bin/python" docs/check_pages.py "$OUT" \
  "cpp/index.html=ffplan C++ API" "cpp/files.html=planner.hpp" \
  "python/index.html=ffplan Python API" "python/generated/ffplan.plan.html=ffplan.plan"

echo "docs: C++ $OUT/cpp/index.html ($n_dox Doxygen warnings), Python $OUT/python/index.html ($n_sph Sphinx warnings)"
if [ "${FFPLAN_DOCS_STRICT:-0}" = 1 ] && [ $((n_dox + n_sph)) -gt 0 ]; then
  echo "docs: FFPLAN_DOCS_STRICT=1 and there are warnings" >&2
  exit 1
fi
