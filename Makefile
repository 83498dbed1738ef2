# Every target creates and uses .venv itself: a fresh clone needs only Python >= 3.11
# and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install run test lint typecheck pytest bench fuzz samples clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "evlog needs Python >= 3.11 (PYTHON=$(PYTHON) is older)"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,dask]'
	@touch $@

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

pytest: $(STAMP)
	$(BIN)/pytest -q

test: lint typecheck pytest

# Regenerate the recordings of sample_data/ from the scenario files beside them.
samples: $(STAMP)
	$(BIN)/python -m evlog.simulate.samples

bench: $(STAMP)
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis
