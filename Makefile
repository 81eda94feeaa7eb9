# Two commands for a newcomer: `make demo` and `make test`. Both set up .venv from the package index.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out/demo

.PHONY: demo playback figures test lint bench fuzz clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[viz,dev,cluster]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/walkopt demo --out $(OUT)
	$(MAKE) playback

# Whole-body playback of the contrast (issue 12, docs/visualization.md): a diagonal push between
# the push tolerances of the linear (0.142 m/s) and the nonlinear MPC (0.167 m/s): the linear MPC
# falls, the nonlinear one recovers by turning a foot. One offline HTML file, its GIF, the figure.
CONTRAST := --scenario diagonal-push --compare linear,nonlinear --set push.time=2.15 --set push.dv=0.154
# The GIF is rendered in Debian's headless Chromium (apt-get install chromium chromium-driver).
playback: $(BIN)/.installed
	$(BIN)/walkopt view $(CONTRAST) --tolerance --html $(OUT)/contrast/playback.html \
		--figure $(OUT)/contrast/contrast.png
	@if [ -x /usr/bin/chromium ] && [ -x /usr/bin/chromedriver ]; then \
		$(BIN)/walkopt view $(CONTRAST) --video $(OUT)/contrast/playback.gif; \
	else echo "no /usr/bin/chromium + chromedriver: $(OUT)/contrast/playback.gif skipped"; fi

# The figures of docs/ that come from the demo and from `walkopt compare` (docs/reproduction.md,
# docs/nonlinear.md); the playback's are written by `make playback`, the studies' by `walkopt studies`.
FIG := out/figures
figures: $(BIN)/.installed
	$(BIN)/walkopt demo --out $(FIG)
	cp $(FIG)/walk/adaptive_top_view.png docs/figures/walk.png
	cp $(FIG)/lateral-push/comparison.png docs/figures/lateral_push.png
	cp $(FIG)/diagonal-push/comparison.png docs/figures/diagonal_push.png
	cp $(FIG)/lateral-push/adaptive_time_series.png docs/figures/lateral_push_time_series.png
	cp $(FIG)/turn-push/turn-push_linear_vs_nonlinear.png docs/figures/nonlinear_turn_push.png
	for s in lateral-push sharp-turn; do \
		$(BIN)/walkopt compare --scenario $$s --no-tolerance --out $(FIG)/$$s-compare && \
		cp $(FIG)/$$s-compare/$$s"_linear_vs_nonlinear.png" docs/figures/nonlinear_$$(echo $$s | tr - _).png; done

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
