# Two entry points a newcomer needs: `make demo` and `make test`. Both create .venv/ first.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
RAY_STAMP := $(VENV)/.installed-ray

.PHONY: setup demo test bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q --upgrade pip
	$(VENV)/bin/python -m pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# the tests also need Ray (the executor's tests start a local cluster); the demo does not
$(RAY_STAMP): $(STAMP)
	$(VENV)/bin/python -m pip install -q -c constraints.txt -e '.[dev,ray]'
	touch $(RAY_STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/alongside demo --out runs/demo

test: $(RAY_STAMP)
	bash scripts/install-ros.sh $(VENV)
	$(VENV)/bin/python -m pytest -n 2

bench: $(STAMP)
	$(VENV)/bin/alongside bench sim --json

clean:
	rm -rf $(VENV) runs
