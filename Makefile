# Two commands: `make run` (set up + serve the dashboard) and `make test` (set up + every test).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
HOST   ?= 127.0.0.1
PORT   ?= 8000
DATA   ?= data

.PHONY: setup run test lint bench chromium samples clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

run: setup
	$(BIN)/homewind serve --host $(HOST) --port $(PORT) --data-dir $(DATA)

# Debian Chromium for the browser tests (Playwright drives it; it never downloads a browser).
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian chromium for the browser tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

lint: setup
	$(BIN)/ruff check backend tests bench

test: setup chromium lint
	$(BIN)/python -m pytest -q

bench: setup chromium
	$(BIN)/python bench/bench_ingest.py
	$(BIN)/python bench/bench_rescue.py
	$(BIN)/python bench/bench_cli.py
	$(BIN)/python bench/bench_loss_sweep.py
	$(BIN)/python bench/bench_fleet.py
	$(BIN)/python bench/bench_api.py
	$(BIN)/python bench/bench_soak.py
	$(BIN)/python bench/bench_frontend.py

samples: setup
	$(BIN)/python -m homewind.synth.samples samples

clean:
	rm -rf $(VENV) artefacts .pytest_cache .ruff_cache .hypothesis
