# ffplan: two commands matter.
#   make demo   - the paper's Section IV example: its numbers and figures
#   make test   - every test (ctest + pytest)
# Both install what is missing on Debian 12 (apt-get as root, a .venv for Python) and then build.
SHELL := /bin/bash
BUILD ?= build
JOBS ?= 2
VENV ?= .venv
PY := $(VENV)/bin/python
APT_PACKAGES := libeigen3-dev libsundials-dev catch2 cmake ninja-build g++ python3 python3-venv python3-dev
PIP_PACKAGES := pybind11 scikit-build-core numpy matplotlib pytest pillow

.PHONY: all deps venv configure build demo test test-cpp test-python bench install clean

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

$(VENV)/.deps-stamp: | deps
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check $(PIP_PACKAGES)
	touch $@

$(VENV)/.ffplan-stamp: $(VENV)/.deps-stamp $(PY_SOURCES)
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PY) -m pip install -q --disable-pip-version-check --no-build-isolation \
	  --config-settings=build-dir=$(PY_BUILD) .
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

test-python: venv
	$(PY) -m pytest -q tests/python

test: test-cpp test-python

clean:
	rm -rf $(BUILD) $(PY_BUILD) ffplan-out
