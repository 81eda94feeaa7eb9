# Two commands for a newcomer: `make demo` and `make test`. Both set up .venv from the package index.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out/demo

.PHONY: demo playback test lint bench fuzz clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[viz,dev,cluster]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/walkopt demo --out $(OUT)
	$(MAKE) playback

# Whole-body playback of the lateral push, fixed vs adaptive footsteps, as one offline HTML file.
playback: $(BIN)/.installed
	$(BIN)/walkopt view --scenario lateral-push --html $(OUT)/lateral-push/playback.html

lint: $(BIN)/.installed
	$(BIN)/ruff check walkopt tests examples
	$(BIN)/ruff format --check walkopt tests examples

test: lint
	$(BIN)/pytest -q

# The CLI fuzz test with many more draws than `make test` runs.
fuzz: $(BIN)/.installed
	WALKOPT_FUZZ_EXAMPLES=2000 $(BIN)/pytest -q tests/test_cli_fuzz.py -k every_command

bench: $(BIN)/.installed
	$(BIN)/walkopt bench

clean:
	rm -rf $(VENV) out .pytest_cache
