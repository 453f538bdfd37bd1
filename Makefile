# jaxcontact: `make demo` and `make test` are all a fresh machine needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_TEST := $(VENV)/.installed-test

.PHONY: demo test test-fast test-isa bench lint format clean docs lammps-plugin

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@ $(STAMP_RUN)

# What the demo compiles goes into jaxcontact's cache (a second run compiles nothing); `jaxcontact
# warmup` compiles the other common calls (minutes, once), and is not needed here.
demo: $(STAMP_RUN)
	$(BIN)/jaxcontact demo --out out
	$(BIN)/jaxcontact reproduce --out out

lint: $(STAMP_TEST)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# The slowest test files first (summed seconds of a cold run with --durations, issue 32's stop, and
# the longest single files, the LAMMPS examples and the notebooks, first of all), so that the two
# workers finish together. (`--no-loadscope-reorder`: xdist would otherwise order the
# files by their number of tests, and a file of five notebooks ran last.) The notebooks share
# compiled executables with the tests through jaxcontact's cache (tests/conftest.py), both ways:
# run after the tests that share them (issue 34's fourth stop, JAX's persistent cache then) they
# took 276 s instead of about 420 s, but those tests then paid the compiles instead, and the suite
# took as long (1678 s against 1668 s).
SLOW_FIRST := tests/test_lammps_examples.py tests/test_notebooks.py tests/test_master.py tests/test_derivatives.py tests/test_calibrate.py tests/test_oblique.py tests/test_calibrate_oblique.py tests/test_posterior_oblique.py tests/test_rolling.py tests/test_reproduce.py tests/test_lammps_soften.py tests/test_api.py tests/test_posterior.py tests/test_captured.py tests/test_posterior_sbc.py tests/test_lammps_oblique.py tests/test_batching.py tests/test_gradients.py tests/test_lammps.py tests/test_calibrate_optax.py tests/test_reference.py tests/test_closed_forms.py tests/test_cli_fit.py tests/test_bad_input.py tests/test_calibrate_soft.py tests/test_cache.py tests/test_properties.py tests/test_chung_ooi.py
TESTS := $(SLOW_FIRST) $(filter-out $(SLOW_FIRST),$(sort $(wildcard tests/test_*.py)))

test: $(STAMP_TEST) lint docs
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder --durations=15 $(TESTS)

# The tests (not lint or docs) with XLA's CPU code limited to an instruction set, as on another CPU:
# `make test-isa ISA=AVX2`. This jaxlib accepts SSE4_2, AVX, AVX2 and AVX512 (default SSE4_2, below
# every x86-64 CPU's own, where vector code changes the last bits: on an AVX2 CPU, AVX2 changes
# nothing; an unknown name is only warned about, "Unknown CPU ISA").
# A test that depends on the last bits of vector code fails here. The run keeps its own cache of
# compiled executables (XLA_FLAGS is part of its key too, but a folder of its own leaves no doubt).
# It also runs XLA's default (MLIR) fusion emitters, which `make test` turns off to compile faster
# (tests/conftest.py), so that the code a user's own `jax.jit` gets is tested too.
ISA ?= SSE4_2
test-isa: $(STAMP_TEST)
	XLA_FLAGS="$(strip --xla_cpu_max_isa=$(ISA) --xla_cpu_use_fusion_emitters=true $(XLA_FLAGS))" \
	JAXCONTACT_CACHE_DIR="$(CURDIR)/.pytest_cache/jaxcontact-executables-isa-$(ISA)" \
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder --durations=15 $(TESTS)

# The inner loop (under 3 minutes on 2 cores): the unit tests, without the notebooks, the full
# reproduction, the slow calibration batches and the tests that start subprocesses.
FAST := tests/test_layers.py tests/test_api.py tests/test_closed_forms.py tests/test_master.py \
	tests/test_root.py tests/test_files.py tests/test_restitution_data.py tests/test_derivatives.py \
	tests/test_convergence.py tests/test_calibration_io.py tests/test_cache.py

test-fast: $(STAMP_TEST)
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow and not subprocess" $(FAST)

# Benchmarks: scripts that print their figures and append them to benchmarks/RESULTS.md.
bench: $(STAMP_TEST)
	$(BIN)/python benchmarks/collide_timing.py
	$(BIN)/python benchmarks/oblique_timing.py
	$(BIN)/python benchmarks/chung_ooi.py
	$(BIN)/python benchmarks/calibration_timing.py
	$(BIN)/python benchmarks/physical_range_sweep.py
	$(BIN)/python benchmarks/derivative_accuracy.py
	$(BIN)/python benchmarks/master_timing.py
	$(BIN)/python benchmarks/compile_timing.py
	$(BIN)/python benchmarks/compile_floor.py
	$(BIN)/python benchmarks/startup_timing.py
	$(BIN)/python benchmarks/posterior_timing.py
	$(BIN)/python benchmarks/posterior_sbc.py
	$(BIN)/python benchmarks/oblique_posterior.py

# The LAMMPS plugin (pair style jc/powerlaw, fix jc/wall/powerlaw), built against the installed
# LAMMPS wheel into ~/.cache/jaxcontact/lammps-plugin/ (the tests build it on first use too).
lammps-plugin: $(STAMP_TEST)
	$(BIN)/python -c "import jaxcontact.lammps as l; print(l.plugin_path())"

# The documentation site (mkdocs.yml), built strictly: any warning fails it.
docs: $(STAMP_TEST)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir out/site

format: $(STAMP_TEST)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf out .pytest_cache .ruff_cache
