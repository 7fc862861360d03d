# ffplan: two commands matter.
#   make demo   - the paper's Section IV example: its numbers and figures
#   make test   - every test (ctest + pytest)
# Both install what is missing on Debian 12 (apt-get as root, a .venv for Python) and then build.
SHELL := /bin/bash
BUILD ?= build
JOBS ?= 2
VENV ?= .venv
PY := $(VENV)/bin/python
APT_PACKAGES := libeigen3-dev libsundials-dev catch2 cmake ninja-build g++ python3 python3-venv python3-dev \
  clang-14 libclang-rt-14-dev
# make firmware (bare-metal Cortex-M4F images run under QEMU; firmware/run_firmware.sh).
APT_PACKAGES += gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
PIP_PACKAGES := pybind11 scikit-build-core numpy matplotlib pytest pillow hypothesis scipy tqdm pyyaml distributed pandas pyarrow
# Test-only, optional: the Pinocchio and toppra cross-checks are skipped where they cannot be installed.
PIP_OPTIONAL := pin toppra

.PHONY: all deps venv configure build demo test test-cpp test-asan test-fuzz test-python bench install clean \
  dist test-wheel docs firmware test-sundials7 lint

all: build

# apt-get only what is missing (dpkg -s is quick and needs no network).
deps:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

configure: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The Python package: a .venv with the build and test tools, and ffplan installed into it
# (pip install --no-build-isolation with a kept build folder, so a rebuild only recompiles what changed).
PY_BUILD ?= $(BUILD)-python
PY_SOURCES := pyproject.toml CMakeLists.txt $(wildcard cmake/*) $(wildcard include/ffplan/*.hpp) \
  $(shell find python -type f -not -path '*/__pycache__/*' 2>/dev/null)

$(VENV)/.deps-stamp: Makefile | deps
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check $(PIP_PACKAGES)
	for p in $(PIP_OPTIONAL); do $(PY) -m pip install -q --disable-pip-version-check $$p || \
	  echo "note: $$p could not be installed; its cross-check will be skipped"; done
	touch $@

# An optimised CVODE for the Python module and the wheel (tools/sundials_build.sh: Debian's SUNDIALS 6.4.1 source
# built with -O2, static; Debian's libsundials is built without optimisation). The C++ build and ctest use the
# system's SUNDIALS. $(call SUNDIALS_OPT_ARG,PREFIX) is PREFIX followed by its CMake package's folder (for
# SUNDIALS_DIR), or nothing where it could not be built (decided when the recipe runs, after the stamp).
SUNDIALS_OPT ?= $(BUILD)-sundials
SUNDIALS_OPT_PKG := $(CURDIR)/$(SUNDIALS_OPT)/prefix/lib/cmake/sundials
$(SUNDIALS_OPT)/.stamp: tools/sundials_build.sh | deps
	JOBS=$(JOBS) ./tools/sundials_build.sh $(SUNDIALS_OPT)
	touch $@
SUNDIALS_OPT_ARG = $$(test -d $(SUNDIALS_OPT_PKG) && echo $(1)$(SUNDIALS_OPT_PKG))

$(VENV)/.ffplan-stamp: $(VENV)/.deps-stamp $(SUNDIALS_OPT)/.stamp $(PY_SOURCES)
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PY) -m pip install -q --disable-pip-version-check --no-build-isolation \
	  --config-settings=build-dir=$(PY_BUILD) $(call SUNDIALS_OPT_ARG,--config-settings=cmake.define.SUNDIALS_DIR=) .
	touch $@

venv: $(VENV)/.ffplan-stamp

demo: build venv
	./$(BUILD)/examples/paper_example $(BUILD)/paper_example.csv
	@echo
	$(VENV)/bin/ffplan example --out ffplan-out
	@echo
	@echo "Figures (after the paper's Figs. 2-6), the GIF and the trajectory (CSV, JSON) are in $(CURDIR)/ffplan-out/"

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The C++ tests again under AddressSanitizer + UndefinedBehaviorSanitizer (the install test is left out).
ASAN_BUILD ?= $(BUILD)-asan
test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -g1" -DFFPLAN_SANITIZE=ON \
	  -DFFPLAN_BUILD_EXAMPLES=OFF
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -E test_install_consumer

# A short libFuzzer run on the core (tests/fuzz/fuzz_core.cpp), seeded with the regression corpus.
FUZZ_SECONDS ?= 30
FUZZ_BIN := $(BUILD)-fuzz/fuzz_core
test-fuzz: deps
	@mkdir -p $(BUILD)-fuzz/corpus
	clang++-14 -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -Iinclude -I/usr/include/eigen3 tests/fuzz/fuzz_core.cpp -o $(FUZZ_BIN)
	$(FUZZ_BIN) tests/fuzz/corpus/*
	set -o pipefail; $(FUZZ_BIN) -max_total_time=$(FUZZ_SECONDS) -max_len=256 -print_final_stats=1 $(BUILD)-fuzz/corpus tests/fuzz/corpus 2>&1 | tail -n 12

test-python: venv
	$(PY) -m pytest -q tests/python

test: test-cpp test-asan test-fuzz test-python test-wheel docs firmware lint

# Release artefacts (packaging/dist.sh): dist/ffplan-X.tar.gz (sdist) and a manylinux wheel with CVODE
# linked in statically (the optimised build above; where it is missing, the system's bundled by auditwheel).
# test-wheel installs that wheel into a fresh venv and runs tests/python against it with the system's SUNDIALS
# hidden (packaging/test_wheel.sh; root, unshare -m).
DIST_BUILD ?= $(BUILD)-dist
$(DIST_BUILD)/.dist-stamp: $(PY_SOURCES) README.md LICENSE $(wildcard licenses/*) packaging/dist.sh $(SUNDIALS_OPT)/.stamp | deps
	JOBS=$(JOBS) SUNDIALS_OPT_PKG=$(SUNDIALS_OPT_PKG) packaging/dist.sh $(DIST_BUILD)
	touch $@

dist: $(DIST_BUILD)/.dist-stamp

test-wheel: dist
	packaging/test_wheel.sh $(DIST_BUILD)

# API reference (packaging/docs.sh): Doxygen (docs/Doxyfile) and Sphinx with numpydoc and MyST (docs/python, on
# the wheel; in the venv build-docs/venv) into build-docs/, every warning an error; then the index pages, the page
# of ffplan.plan and two derivation pages checked in headless Chromium (docs/check_pages.py; screenshots in
# build-docs/screens/). tests/python/test_docstrings.py (in test-python) lists any public callable without
# numpydoc Parameters / Returns or with an untyped signature.
DOCS_APT := doxygen chromium
docs: dist
	@missing=""; for p in $(DOCS_APT); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	packaging/docs.sh $(BUILD)-docs

# Bare metal: the core on a Cortex-M4F (float and double images in build-firmware/, newlib-nano, no heap or printf
# symbols), run under qemu-system-arm mps2-an386 with semihosting and compared with the host's double results.
firmware: deps
	./firmware/run_firmware.sh

# Static analysis of include/ffplan: clang-tidy (.clang-tidy) and cppcheck through lint/ffplan_lint.cpp (every entry
# point instantiated for float and double); known findings and suppressions are listed with reasons in lint/.
# Its tools are installed here, not by deps (make test does not need them).
LINT_APT := clang-tidy-14 cppcheck
lint: deps
	@missing=""; for p in $(LINT_APT); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	python3 lint/run_lint.py

# The verify target and its suites against SUNDIALS 7 (Debian 12 has 6.4.1): from the sundials4py wheel on PyPI
# (tools/sundials7_check.sh says how). Not part of make test: it downloads a 38 MB wheel.
test-sundials7: deps
	./tools/sundials7_check.sh

# Benchmarks (never part of make test): C++ at -O3 -DNDEBUG, then Python against NumPy / SciPy; both with the
# optimised CVODE that the Python module and the wheel link (where it could be built).
BENCH_BUILD ?= $(BUILD)-bench
bench: deps venv
	cmake -S . -B $(BENCH_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DFFPLAN_BUILD_BENCH=ON \
	  -DFFPLAN_BUILD_TESTS=OFF -DFFPLAN_BUILD_EXAMPLES=OFF $(call SUNDIALS_OPT_ARG,-DSUNDIALS_DIR=) \
	  -DFFPLAN_PINOCCHIO_PREFIX="$$($(PY) -c 'import pathlib, pinocchio; print(pathlib.Path(pinocchio.__file__).parents[4])' 2>/dev/null)"
	cmake --build $(BENCH_BUILD) -j $(JOBS)
	./$(BENCH_BUILD)/bench/bench_core
	./$(BENCH_BUILD)/bench/bench_plan_distribution
	@if [ -x $(BENCH_BUILD)/bench/bench_pinocchio ]; then ./$(BENCH_BUILD)/bench/bench_pinocchio; \
	  else echo "bench_pinocchio: skipped (pin is not installed in $(VENV))"; fi
	@if [ -f bench/bench_python.py ]; then $(PY) bench/bench_python.py; fi
	$(PY) bench/bench_limits.py
	$(PY) bench/bench_campaign.py

clean:
	rm -rf $(BUILD) $(PY_BUILD) $(ASAN_BUILD) $(BENCH_BUILD) $(BUILD)-fuzz ffplan-out $(DIST_BUILD) dist $(BUILD)-docs build-firmware build-sundials7 build-sundials7-prefix $(SUNDIALS_OPT)
