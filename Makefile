# Two commands do all the set-up: `make run` and `make test`.
# Both build .venv from pyproject.toml on first use (and again when it changes).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test check bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	# compile the cliff loop and the robot's camera and sampling now, once, not in the first run (study/warm.py)
	$(BIN)/python -m study.warm
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/coachlab serve

# Three workers on two cores: much of the suite waits on a browser, a server or a socket,
# which a third worker fills; worksteal hands the last long tests to idle workers.
test: $(STAMP)
	$(BIN)/python -m pytest -n 3 --dist worksteal tests

# The fast tests only (no browser, no server subprocesses, no long training), for the edit-test loop.
check: $(STAMP)
	$(BIN)/python -m pytest -n 3 --dist worksteal -m "not browser and not slow" tests

bench: $(STAMP)
	for b in tests/bench/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
