# Every target works on a fresh machine: it creates .venv and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-slow demo serve bench reproduce clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# torch first, pinned, so that no dependency pulls a multi-GB CUDA build.
# Chromium from Debian for the booth's browser tests (Playwright cannot download its own browser here).
$(STAMP): $(BIN)/python pyproject.toml src/robocodraw/planning/_sparse_engine.c
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	test -x /usr/bin/chromium || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
		|| echo "warning: could not install chromium (apt-get needs root); the booth's browser tests will be skipped"
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

demo: $(STAMP)
	$(BIN)/robocodraw draw src/robocodraw/data/examples/photo.jpg --out out/demo --gif
	@echo "results in out/demo/: report.png (the whole pipeline), drawing.gif (the simulated drawing),"
	@echo "plan.svg, program.urscript, summary.json (seconds per stage, strokes, estimated drawing time)"

serve: $(STAMP)
	$(BIN)/robocodraw serve

bench: $(STAMP)
	for script in benchmarks/[a-z]*.py; do $(BIN)/python $$script || exit 1; done

# The paper's experiments (Table 1, Table 2, timings) -> docs/reproduction.md; needs ../shared/data/faces.
reproduce: $(STAMP)
	$(BIN)/robocodraw bench paper --out docs/reproduction.md

clean:
	rm -rf $(VENV) out build dist src/*.egg-info
