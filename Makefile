# Every target creates and uses .venv itself: a fresh clone needs only Python >= 3.11
# and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install warm run test test-all lint typecheck pytest pytest-all check-samples bench fuzz samples clean

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "evlog needs Python >= 3.11 (PYTHON=$(PYTHON) is older)"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev,dask]'
	@$(MAKE) --no-print-directory warm
	@touch $@

# numba compiles evlog's kernels at their first call and caches them beside the
# modules: compiled here once, make run's first run reports the speed of later ones
# (a run that still compiles says so, and leaves that time out of its rate). evlog's
# bytecode is written here too, as pip writes an installed package's: where Python
# writes none (PYTHONDONTWRITEBYTECODE), every start compiled each module it imports
# (evlog info: 2.4x import numpy instead of 1.7-2.0x, bench/README.md#start-up).
warm:
	@$(BIN)/python -m compileall -q evlog > /dev/null
	@echo "compiling evlog's kernels (once)"
	@tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && \
		$(BIN)/evlog process sample_data/paper.mcap -o "$$tmp/paper.run.mcap" -q --cell 36,28 \
			> /dev/null && \
		$(BIN)/evlog process sample_data/depth_camera.mcap -o "$$tmp/depth.run.mcap" -q > /dev/null

# The main job on the bundled sample: the paper's scenario, with the person's cell
# (row 36, column 28) tracked in the timeline.
run: $(STAMP)
	$(BIN)/evlog process sample_data/paper.mcap -o out/paper.run.mcap --csv out/paper \
		--cell 36,28 --force
	@echo "results: out/paper.run.mcap (open it in Foxglove), out/paper/frames.csv, out/paper/timeline.csv"

lint: $(STAMP)
	$(BIN)/ruff check evlog tests bench
	$(BIN)/ruff format --check evlog tests bench

typecheck: $(STAMP)
	$(BIN)/mypy

# make test leaves out the tests marked slow (tests/conftest.py's SLOW and PROPERTIES,
# and @pytest.mark.slow); each path they cover keeps a fast test in make test, and every
# fault of docs/robustness.md one (tests/test_slow_marks.py). make test-all runs them
# too; CI runs make test-all.
# pytest runs on every core (pytest-xdist); the tests of a module stay on one worker
# (--dist loadfile), so that a module-scoped fixture processes its recording once.
# PYTEST_JOBS=0 runs them all in one process (pdb, or a host busy with other work).
PYTEST_JOBS ?= auto
PYTEST_ARGS := -n $(PYTEST_JOBS) --dist loadfile

pytest: $(STAMP)
	$(BIN)/pytest -q -m "not slow" $(PYTEST_ARGS)

pytest-all: $(STAMP)
	$(BIN)/pytest -q $(PYTEST_ARGS)

# evlog's own CI gate: process each sample and check the run against the
# expectations beside it (sample_data/NAME.expect.yaml). Runs and JUnit reports go
# to a folder of their own, out/check/, so that make test never replaces what
# make run wrote (out/paper.run.mcap, out/paper/). The corridor (the benchmark:
# 600 frames of 400 x 400 cells) keeps every 5th frame's grid only, so that the
# gate takes seconds.
SAMPLES := paper occlusion depth_camera corridor
CHECK_OUT := out/check
PROCESS_corridor := --set output.every=5 --set output.perception=false

check-samples: $(SAMPLES:%=check-sample-%)

check-sample-%: $(STAMP)
	@$(BIN)/evlog process sample_data/$*.mcap -o $(CHECK_OUT)/$*.run.mcap --force -q \
		$(PROCESS_$*)
	@$(BIN)/evlog check $(CHECK_OUT)/$*.run.mcap --expect sample_data/$*.expect.yaml \
		--junit $(CHECK_OUT)/$*.junit.xml

test: lint typecheck pytest check-samples

test-all: lint typecheck pytest-all check-samples

# Regenerate the recordings of sample_data/ from the scenario files beside them.
samples: $(STAMP)
	$(BIN)/python -m evlog.simulate.samples

bench: $(STAMP)
	$(BIN)/python -m bench

# Long fuzzing: the tests marked fuzz (random messages through the adapters and
# frames, random damage to recordings through the readers, and the slow property tests
# of tests/conftest.py's PROPERTIES) with the hypothesis profile "fuzz": random
# examples, 2000 for each fuzz test (EVLOG_FUZZ_EXAMPLES=N to change), the sample
# recordings damaged too. make test runs the fuzz tests with a few fixed examples.
fuzz: $(STAMP)
	HYPOTHESIS_PROFILE=fuzz $(BIN)/pytest -q -m fuzz -p no:cacheprovider

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis
