# radseg: the two commands of the README are `make repro` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-radseg

.PHONY: repro test install lint bench clean-venv

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# Reinstall only when the project metadata or the pinned versions change (constraints.txt: every dependency's
# exact version, so an install next year resolves what this one did).
$(STAMP): pyproject.toml constraints.txt | $(BIN)/python
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# dvc runs each stage's `python -m stages.<name>` in a shell: put the venv first on PATH.
repro: export PATH := $(CURDIR)/$(BIN):$(PATH)
repro: install
	dvc config core.analytics false
	dvc repro
	$(BIN)/python -m stages.report_readme   # the README's result tables, from data/metrics/*.json

lint: install
	$(BIN)/ruff check .

# Two test processes (pytest-xdist), one test file each at a time (--dist loadfile: a module's fixtures are built
# once): most tests run one single-threaded stage after another, so on 2 cores this halves the suite's wall time.
test: install lint
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

bench: install
	@for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean-venv:
	rm -rf $(VENV)
