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
# Installing ends by compiling the kernels once (Numba caches them on disk), so that the
# first real run does not pay for it.
$(VENV)/.stamp-run: pyproject.toml | $(BIN)/activate
	$(PY) -m pip install --quiet -e .
	$(BIN)/apfnav run paper-2 > /dev/null
	touch $@

$(VENV)/.stamp-dev: pyproject.toml | $(BIN)/activate
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.stamp-run

demo: $(VENV)/.stamp-run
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

pytest: $(VENV)/.stamp-dev browser
	$(BIN)/pytest -q

test: lint typecheck pytest

bench: $(VENV)/.stamp-dev
	$(PY) -m benchmarks.run --out out/bench

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
