# vrdagger: `make up` sets up and runs the app; `make test` sets up and runs every test suite.
# Both are idempotent: each step is redone only when its inputs changed.

SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMPS := .stamps
export MUJOCO_GL ?= egl
export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD := 1

# Debian packages: headless MuJoCo rendering (EGL and OSMesa through Mesa) for the app; a browser and the
# database/broker servers for the tests (started by the tests on loopback when none is running).
APT_RUNTIME := libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libosmesa6
APT_TEST := chromium redis-server postgresql

FRONTEND_SOURCES := $(shell find frontend/src frontend/index.html frontend/vite.config.ts frontend/tsconfig*.json -type f 2>/dev/null) docs/protocol-vectors.json

.PHONY: up test setup setup-test bench lint clean

up: setup
	$(BIN)/vrdagger up

test: setup setup-test
	$(BIN)/python -m pytest backend/tests worker/tests -q
	cd frontend && npm test
	cd e2e && npx playwright test

setup: $(STAMPS)/apt-runtime $(STAMPS)/venv frontend/dist/index.html

setup-test: $(STAMPS)/apt-test $(STAMPS)/e2e-npm

bench: setup $(STAMPS)/venv-bench
	@for script in benchmarks/*.py; do echo "== $$script"; $(BIN)/python $$script || exit 1; done

lint: $(STAMPS)/venv
	$(BIN)/ruff check backend worker benchmarks

$(STAMPS):
	mkdir -p $(STAMPS)

# Install only what is missing, and only when we may (root); otherwise say what to install.
define apt_ensure
	@missing=""; for pkg in $(1); do dpkg -s $$pkg >/dev/null 2>&1 || missing="$$missing $$pkg"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "apt-get install$$missing"; apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	  else echo "warning: missing Debian packages:$$missing (run as root or install them)"; fi; \
	fi
endef

$(STAMPS)/apt-runtime: | $(STAMPS)
	$(call apt_ensure,$(APT_RUNTIME))
	touch $@

$(STAMPS)/apt-test: | $(STAMPS)
	$(call apt_ensure,$(APT_TEST))
	touch $@

$(STAMPS)/venv: backend/pyproject.toml worker/pyproject.toml | $(STAMPS)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -e './backend[test]' -e ./worker
	touch $@

$(STAMPS)/venv-bench: $(STAMPS)/venv
	$(BIN)/pip install -q -e './backend[test,bench]'
	touch $@

$(STAMPS)/frontend-npm: frontend/package-lock.json | $(STAMPS)
	cd frontend && npm ci --no-audit --no-fund
	touch $@

frontend/dist/index.html: $(STAMPS)/frontend-npm $(FRONTEND_SOURCES)
	cd frontend && npm run build

$(STAMPS)/e2e-npm: e2e/package-lock.json | $(STAMPS)
	cd e2e && npm ci --no-audit --no-fund
	touch $@

clean:
	rm -rf $(STAMPS) frontend/dist e2e/test-results
