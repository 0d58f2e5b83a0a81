# Two entry points a newcomer needs: `make demo` and `make test`. Both create .venv/ first.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: setup demo test bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q --upgrade pip
	$(VENV)/bin/python -m pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/alongside demo --out runs/demo

test: $(STAMP)
	bash scripts/install-ros.sh $(VENV)
	$(VENV)/bin/python -m pytest -n 2

bench: $(STAMP)
	$(VENV)/bin/alongside bench sim --json

clean:
	rm -rf $(VENV) runs
