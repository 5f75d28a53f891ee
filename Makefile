# Quick start: `make run` and `make test` (set up .venv on first use).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := 1

.PHONY: run test test-fast lint mlflow-ui clean-venv

$(BIN)/activate: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(BIN)/activate

run: $(BIN)/activate
	$(BIN)/python -m adapt.train env=deepsea n=10

test: $(BIN)/activate
	$(BIN)/python -m pytest -q

test-fast: $(BIN)/activate
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(BIN)/activate
	$(BIN)/ruff check adapt tests

mlflow-ui: $(BIN)/activate
	$(BIN)/mlflow ui --backend-store-uri sqlite:///$(CURDIR)/mlflow.db --host 127.0.0.1 --port 5000

clean-venv:
	rm -rf $(VENV)
