# heural: make help lists the targets. Every target creates .venv and installs what it needs.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: help run test test-all bench scale tables results reproduce lock clean

# make tables reads every eval.parquet under this folder, of one test stream (STREAM=development: the lists
# choices were made on; default: the sealed stream when a run has it).
RUNS ?= runs
STREAM ?=
# make bench BASE=REV times this tree against git revision REV.
BASE ?=
# make results ONLY='table1/*' runs only the results/ folders matching the glob(s).
ONLY ?=
# make reproduce RUN=DIR trains the run in DIR again; OUT=DIR2 trains into DIR2 instead of a fresh temporary folder.
RUN ?=
OUT ?=

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

# Every package at the exact version and hash of requirements.lock, torch's CPU build (2.13.0+cpu) among them, and
# nothing resolved on the day: a changed lock rebuilds the venv from scratch, so no package outlives its pin.
# heural itself goes in editable, built with the lock's setuptools rather than whatever the registry serves.
LOCK := requirements.lock
$(STAMP): $(LOCK) pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes --no-deps -r $(LOCK)
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# make lock refreshes requirements.lock from pyproject.toml with pip-tools, in a venv of its own: pins that still
# satisfy pyproject.toml stay; UPGRADE=1 takes the newest versions that do. docs/install.md says why pip-tools.
LOCK_VENV := .venv-lock
PIP_TOOLS := pip-tools==7.7.0
UPGRADE ?=

run: $(STAMP) ## Install, then a few minutes' experiment: train the agent briefly, evaluate it beside the baselines, record, write episode.rrd
	$(PY) -m heural.run experiment=quickstart

test: $(STAMP) ## Install, then run the test suite (without the slow tests)
	$(PY) -m pytest -q

test-all: $(STAMP) ## Install, then run every test, slow ones included
	$(PY) -m pytest -q -m ''

bench: $(STAMP) ## Install, then time the simulator per task (a Markdown table); BASE=REV: ratios against git revision REV, side by side
	$(PY) -m heural.bench $(if $(BASE),--base $(BASE))

scale: $(STAMP) ## Install, then each planner for 100 to 1,600 robots on the warehouse map, with charging (one dock per 8 robots) and without: both tables, their data and plots in results/scale/ and docs/
	$(PY) -m heural.bench scale --data results/scale/charging.json --plot docs/scale.png | tee results/scale/charging.md
	$(PY) -m heural.bench scale --data results/scale/no_charging.json --plot docs/scale_nocharging.png charging=false | tee results/scale/no_charging.md

tables: $(STAMP) ## Install, then build the paper's Tables 1-6, Figure 3 and REPORT.md from runs/ (or RUNS=DIR) into analysis/out/
	$(PY) -m analysis.tables --runs $(RUNS) $(if $(STREAM),--stream $(STREAM))

results: $(STAMP) ## Install, then run every run behind results/ not yet finished (CPU-hours; stop and start at will; ONLY=GLOB for a part)
	$(PY) -m analysis.rebuild $(if $(ONLY),--only $(ONLY))

reproduce: $(STAMP) ## Install, then train RUN=results/... again from its recorded config and threads (into OUT=DIR or a temporary folder) and compare train.csv and the checkpoints bit for bit: exit 0 the same, 1 not
	$(PY) -m heural.reproduce $(RUN) $(if $(OUT),--out $(OUT))

lock: ## Refresh requirements.lock from pyproject.toml (UPGRADE=1: newest allowed versions); the next target reinstalls
	test -x $(LOCK_VENV)/bin/pip-compile || ($(PYTHON) -m venv $(LOCK_VENV) && $(LOCK_VENV)/bin/pip install --quiet $(PIP_TOOLS))
	$(LOCK_VENV)/bin/pip-compile --quiet --generate-hashes --allow-unsafe --extra test --extra tracking --extra browser --all-build-deps --strip-extras \
	    --no-emit-index-url --no-emit-find-links $(if $(UPGRADE),--upgrade) --output-file $(LOCK) pyproject.toml

clean: ## Remove the virtual environment and caches (runs/ is kept)
	rm -rf $(VENV) $(LOCK_VENV) .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
