# Two commands:  make report   (builds reports/malibu.html)   and   make test
# Each sets up a local virtual environment (.venv) on first use.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
VEHICLE ?= malibu
# A local folder of EPA schedules (udds.csv, hwfet.csv, us06.csv, la92.csv) replaces the download.
CYCLES_MIRROR ?= $(if $(wildcard ../shared/data/cycles/udds.csv),../shared/data/cycles,)
SNAKE_CONFIG := $(if $(CYCLES_MIRROR),--config cycles_mirror=$(CYCLES_MIRROR),)

.PHONY: report test check bench bench-sweep bench-pipeline bench-instructions bench-vs-fastsim test-cluster clean uncertainty \
	report-uncertainty bench-uncertainty coverage noise-refusals \
	validation report-validation

SHELL := /bin/bash
PIP_LOG := $(VENV)/pip-install.log
# pip's output goes whole to $(PIP_LOG); the console gets a dot per package pip collects, then
# the install step (the long part) and the count, or the log's last lines when pip fails
PIP_PROGRESS := awk '/^Collecting /{ if (!n) printf "  collecting"; n++; printf "."; fflush() } \
  /^Installing collected packages:/{ printf "\n  installing %d packages (the long part) ...\n", split($$0, a, ","); fflush() } \
  /^Successfully installed/{ print "  installed " NF - 2 " packages" }'

$(BIN)/.installed: pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "Setting up $(VENV): pip installs the project and its dependencies (a minute or two the first time; log $(PIP_LOG))"
	@set -o pipefail; { $(BIN)/python -m pip install -q --upgrade pip && $(BIN)/python -m pip install -e '.[test]'; } 2>&1 \
	  | tee $(PIP_LOG) | $(PIP_PROGRESS) \
	  || { echo "pip install failed; the last lines of $(PIP_LOG):"; tail -n 25 $(PIP_LOG); exit 1; }
	@# the project's own bytecode, as pip writes it for every package it installs (an editable install
	@# gets none): where PYTHONDONTWRITEBYTECODE is set, each process would compile the sources it
	@# imports again (0.3-0.4 s of every Snakemake start); a stale file is recompiled, never used
	@$(BIN)/python -m compileall -q -j 0 pipeline simulate reporting kitgen workflow >/dev/null
	@touch $@

report: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE).html $(SNAKE_CONFIG)

# the tests on TEST_WORKERS processes (pytest-xdist; auto: one per core); a test's group, set in
# tests/conftest.py, keeps the tests that share a built project on one worker. TEST_WORKERS=0: one process
TEST_WORKERS ?= auto
test: $(BIN)/.installed
	CYCLES_MIRROR=$(CYCLES_MIRROR) $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

check: $(BIN)/.installed
	$(BIN)/python -m pipeline check $(VEHICLE)

bench: $(BIN)/.installed
	$(BIN)/python -m simulate bench $(VEHICLE)

# STUDY=bench10000 for the scale benchmark (10,000 variants x 4 cycles)
STUDY ?= bench1000
bench-sweep: $(BIN)/.installed
	rm -rf reports/studies/$(STUDY)
	time $(BIN)/snakemake --cores 2 reports/studies/$(STUDY)/summary.html $(SNAKE_CONFIG)

bench-pipeline:
	bash bench/pipeline.sh $(CYCLES_MIRROR)

# instructions a step, counted by valgrind's callgrind (no timing noise; needs valgrind and gcc)
bench-instructions: $(BIN)/.installed
	$(BIN)/python bench/step_instructions.py --vehicle $(VEHICLE)

# Uncertainty (docs/uncertainty.md): the intervals and variance shares, and the report that shows them
uncertainty: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE)/uncertainty.csv $(SNAKE_CONFIG)

report-uncertainty: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE).html $(SNAKE_CONFIG) $(if $(CYCLES_MIRROR),,--config) "uncertainty={in_report: true}"

# Validation (docs/validation.md): the V&V 20 table (u_num, u_input, u_method, u_D), and the report that shows it
validation: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE)/validation.csv $(SNAKE_CONFIG)

report-validation: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE).html $(SNAKE_CONFIG) $(if $(CYCLES_MIRROR),,--config) "validation={in_report: true}"

bench-uncertainty: $(BIN)/.installed
	bash bench/uncertainty.sh $(VEHICLE) 2 $(CYCLES_MIRROR)

# Coverage of the 95 % intervals on the synthetic kit over generator noise seeds (a few minutes per seed)
SEEDS ?= 1 2 3 4 5 6 7 8
COVERAGE_REPLICATES ?= 100
COVERAGE_METHOD_REPLICATES ?= 20
# the seeds split over COVERAGE_JOBS processes (round robin, one table each), then one summary of them all
COVERAGE_JOBS ?= $(shell nproc 2>/dev/null || echo 1)
coverage: $(BIN)/.installed
	@mkdir -p reports/coverage && rm -f reports/coverage/part-*.csv
	@seeds=($(SEEDS)); pids=(); for j in $$(seq 0 $$(($(COVERAGE_JOBS) - 1))); do \
	  mine=(); for i in "$${!seeds[@]}"; do [ $$((i % $(COVERAGE_JOBS))) -eq $$j ] && mine+=("$${seeds[$$i]}"); done; \
	  [ $${#mine[@]} -eq 0 ] && continue; \
	  $(BIN)/python bench/interval_coverage.py --seeds "$${mine[@]}" --replicates $(COVERAGE_REPLICATES) \
	    --method-replicates $(COVERAGE_METHOD_REPLICATES) $(if $(CYCLES_MIRROR),--cycles-mirror $(CYCLES_MIRROR),) \
	    --out reports/coverage/part-$$j.csv > reports/coverage/part-$$j.log 2>&1 & pids+=($$!); \
	done; status=0; for p in "$${pids[@]}"; do wait $$p || status=1; done; \
	[ $$status -eq 0 ] || { echo "a coverage process failed; see reports/coverage/part-*.log"; exit 1; }
	$(BIN)/python bench/interval_coverage.py --tables reports/coverage/part-*.csv --out reports/coverage/synth8.csv

# Does the kit validation refuse synth8 (and its gearbox variants) for test-cell noise alone? (about 1 s a seed)
NOISE_SEEDS ?= 200
noise-refusals: $(BIN)/.installed
	$(BIN)/python bench/noise_refusals.py --seeds $(NOISE_SEEDS)

# FASTSim 3.1 beside our simulator, alternating the two (the optional `bench` extra, installed here):
# a. both at their defaults, b. both on the same 0.01 s schedule, c. each one's fuel change to a finer step
ROUNDS ?= 5
bench-vs-fastsim: $(BIN)/.installed
	@$(BIN)/python -c "import fastsim" 2>/dev/null || { echo "installing the bench extra (FASTSim 3.1)"; \
	  $(BIN)/python -m pip install -q -e '.[bench]'; }
	$(BIN)/python bench/vs_fastsim.py $(VEHICLE) --rounds $(ROUNDS)

# A single-node SLURM on this host (needs root; installs slurm-wlm and munge), one small sweep
# through Snakemake's SLURM executor, results compared with a local run (docs/studies.md)
test-cluster: $(BIN)/.installed
	bash bench/cluster/run.sh $(CYCLES_MIRROR)

clean:
	rm -rf derived reports/$(VEHICLE).html reports/$(VEHICLE) logs .snakemake
