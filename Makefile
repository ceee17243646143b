# Quick start: `make demo` (install + run the default scenario), `make test` (install + full suite).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench docs clean browser check-install readme-gif

$(STAMP): pyproject.toml requirements.lock
	@echo "installing ntrailer and its locked dependencies into $(VENV) (a few minutes on a fresh clone)"
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)
	@echo "installed: $(BIN)/ntrailer"

demo: $(STAMP)
	mkdir -p out
	$(BIN)/ntrailer simulate --config examples/demo.toml --out out/demo.nc --plot out/demo.png --overwrite

# The explorer's browser test drives Debian's chromium (installed here when missing; needs root).
browser:
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium)

test: $(STAMP) browser
	$(BIN)/python -m pytest -n 2 --dist worksteal --durations=30

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_engines.py
	$(BIN)/python benchmarks/bench_verify.py
	$(BIN)/python benchmarks/bench_jax.py
	$(BIN)/python benchmarks/bench_ensemble.py
	$(BIN)/python benchmarks/bench_threshold.py
	$(BIN)/python benchmarks/bench_cli.py
	$(BIN)/python benchmarks/bench_general.py
	$(BIN)/python benchmarks/bench_plan.py
	$(BIN)/python benchmarks/bench_steered.py
	$(BIN)/python benchmarks/bench_optimal.py
	$(BIN)/python benchmarks/bench_gym.py
	$(BIN)/python benchmarks/bench_search.py
	$(BIN)/python benchmarks/bench_control.py
	$(BIN)/python benchmarks/bench_animate.py

# A plain `pip install ".[all]"` as users type it (fresh venv, no lock), for every Python on this machine that
# pyproject admits, then `ntrailer --version` and a two-second heyoka run in each (.ci/check-install).
check-install:
	.ci/check-install

# The documentation site (Sphinx, PyData theme, numpydoc, an executed sphinx-gallery); warnings are errors.
docs: $(STAMP) browser
	@echo "building the documentation (the gallery's examples run: a few minutes)"
	$(BIN)/sphinx-build -E -W --keep-going -q -b html docs out/docs  # -E: a fresh environment, no stale references
	$(BIN)/python -m pytest -q -p no:cacheprovider tests/test_site.py  # each page kind in chromium, offline
	@echo "documentation: out/docs/index.html"

# The README's picture, made by the tour's own two commands (a plan, then its animation).
readme-gif: $(STAMP)
	mkdir -p out
	$(BIN)/ntrailer plan --method optimal --preset tractor-semitrailer --scene loading-dock --out out/dock.nc --overwrite --quiet
	$(BIN)/ntrailer animate out/dock.nc --plot docs/_static/truck-dock.gif --fixed --size 800x450 --frames 80 --fps 16 --overwrite --quiet

clean:
	rm -rf $(VENV) out .pytest_cache docs/generated docs/auto_examples
