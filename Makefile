# Two commands:  make report   (builds reports/malibu.html)   and   make test
# Each sets up a local virtual environment (.venv) on first use.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
VEHICLE ?= malibu
# A local folder of EPA schedules (udds.csv, hwfet.csv, us06.csv, la92.csv) replaces the download.
CYCLES_MIRROR ?= $(if $(wildcard ../shared/data/cycles/udds.csv),../shared/data/cycles,)
SNAKE_CONFIG := $(if $(CYCLES_MIRROR),--config cycles_mirror=$(CYCLES_MIRROR),)

.PHONY: report test check bench bench-sweep bench-pipeline clean

$(BIN)/.installed: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

report: $(BIN)/.installed
	$(BIN)/snakemake reports/$(VEHICLE).html $(SNAKE_CONFIG)

test: $(BIN)/.installed
	CYCLES_MIRROR=$(CYCLES_MIRROR) $(BIN)/python -m pytest -q

check: $(BIN)/.installed
	$(BIN)/python -m pipeline check $(VEHICLE)

bench: $(BIN)/.installed
	$(BIN)/python -m simulate bench $(VEHICLE)

bench-sweep: $(BIN)/.installed
	rm -rf reports/studies/bench1000
	time $(BIN)/snakemake --cores 2 reports/studies/bench1000/summary.html $(SNAKE_CONFIG)

bench-pipeline:
	bash bench/pipeline.sh $(CYCLES_MIRROR)

clean:
	rm -rf derived reports/$(VEHICLE).html reports/$(VEHICLE) logs .snakemake
