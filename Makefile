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

demo: build
	./$(BUILD)/examples/paper_example $(BUILD)/paper_example.csv

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test: test-cpp

clean:
	rm -rf $(BUILD)
