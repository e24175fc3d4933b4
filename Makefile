# apfnav: set-up and checks. Everything runs from a fresh clone with only Python 3.11+ and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python

.PHONY: demo test lint typecheck pytest bench clean browser

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# The runtime install (for `make demo`) and the dev install (for `make test`) are stamped
# separately, so `make test` after `make demo` still adds the dev extras.
# `apfnav warmup` compiles every kernel that run, batch (float64 and float32), reproduce and
# the benchmarks use, once (Numba caches them on disk): no later command compiles. With a warm
# cache it only loads them (about a second), so `make demo` runs it every time.
$(VENV)/.stamp-run: pyproject.toml | $(BIN)/activate
	$(PY) -m pip install --quiet -e .
	touch $@

$(VENV)/.stamp-dev: pyproject.toml | $(BIN)/activate
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.stamp-run

demo: $(VENV)/.stamp-run
	$(BIN)/apfnav warmup
	$(BIN)/apfnav reproduce --out out

lint: $(VENV)/.stamp-dev
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

typecheck: $(VENV)/.stamp-dev
	$(BIN)/mypy

# The report's browser test needs Debian's chromium and chromium-driver: installed here when
# /usr/bin/chromium is missing and make runs as root (CI); otherwise that test skips, loudly.
browser:
	@if [ ! -x /usr/bin/chromium ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium chromium-driver; \
	  else \
	    echo "make: no /usr/bin/chromium and not root: the report's browser test will skip"; \
	  fi; \
	fi

# `make test` leaves out the tests marked slow (tests/conftest.py says which and why);
# `make test SLOW=1`, which CI runs, runs every test.
PYTEST_SELECT := $(if $(SLOW),,-m "not slow")

pytest: $(VENV)/.stamp-dev browser
	$(BIN)/pytest -q $(PYTEST_SELECT)

test: lint typecheck pytest

bench: $(VENV)/.stamp-dev
	$(PY) -m benchmarks.run --out out/bench

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
