# Every target works on a fresh machine: it creates .venv and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
BASE := $(VENV)/.installed-base
STAMP := $(VENV)/.installed
# PyTorch's CPU build (training and tests only; drawing needs no torch); PyPI's default on Linux is CUDA, several GB.
# The "+cpu" local version exists only as the CPU build (on PyTorch's CPU index or a local wheel folder), so no
# fallback can quietly pull the CUDA build.
TORCH := torch==2.13.0+cpu
TORCH_CPU_INDEX := https://download.pytorch.org/whl/cpu

.PHONY: install test lint demo serve bench reproduce clean clean-kernels

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# The base install: everything that draws (make demo). No torch, numba or dlib.
$(BASE): $(BIN)/python pyproject.toml src/robocodraw/planning/_sparse_engine.c
	$(BIN)/pip install -q -e .
	touch $(BASE)

# Everything (make test): torch's CPU build first, named explicitly, so that no extra pulls a CUDA build;
# then [dev]. Chromium from Debian for the booth's browser tests, and OSMesa/EGL for the twin's offscreen
# video, where apt-get may run (as root); without them those tests are skipped with one line.
$(STAMP): $(BASE)
	$(BIN)/pip install -q --retries 1 --timeout 10 --index-url $(TORCH_CPU_INDEX) '$(TORCH)' || $(BIN)/pip install -q '$(TORCH)' \
		|| { echo "error: PyTorch's CPU build ($(TORCH)) is on neither $(TORCH_CPU_INDEX) nor a local wheel folder;" \
		"install it by hand (pip install '$(TORCH)' --index-url $(TORCH_CPU_INDEX)) and rerun make: the CUDA build is never installed"; exit 1; }
	$(BIN)/pip install -q -e '.[dev]'
	test -x /usr/bin/chromium || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
		|| echo "note: chromium could not be installed (apt-get needs root): the booth's browser tests will be skipped"
	ldconfig -p | grep -q libOSMesa || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
		libosmesa6 libegl1 libgl1-mesa-dri) || echo "note: the OpenGL libraries could not be installed: the twin's video test will be skipped"
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP) lint
	$(BIN)/python -m pytest -q --durations=10

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks tools
	$(BIN)/bandit -q -r src

demo: $(BASE)
	$(BIN)/robocodraw draw src/robocodraw/data/examples/photo.jpg --out out/demo --gif
	@echo "results in out/demo/: report.png (the whole pipeline), drawing.gif (the simulated drawing),"
	@echo "plan.svg, program.urscript, summary.json (seconds per stage, strokes, estimated drawing time)"

serve: $(BASE)
	$(BIN)/robocodraw serve

bench: $(STAMP)
	for script in benchmarks/[a-z]*.py; do $(BIN)/python $$script || exit 1; done

# The paper's experiments (Table 1, Table 2, timings) -> docs/reproduction.md; needs ../shared/data/faces.
reproduce: $(STAMP)
	$(BIN)/robocodraw bench paper --out docs/reproduction.md

# Numba's compiled kernels (cached beside the sources; a cached caller does not notice an edited kernel).
clean-kernels:
	find src -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' \) -delete

clean: clean-kernels
	rm -rf $(VENV) out build dist src/*.egg-info
