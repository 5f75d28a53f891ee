# Quick start: `make run` and `make test` (set up .venv on first use).
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := 1

.PHONY: run test test-fast lint bench mlflow-ui mlflow-server postgres clean-venv

$(BIN)/activate: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,cluster]'
	touch $(BIN)/activate

run: $(BIN)/activate
	$(BIN)/python -m adapt.train env=deepsea n=10

test: $(BIN)/activate
	$(BIN)/python -m pytest -q

test-fast: $(BIN)/activate
	$(BIN)/python -m pytest -q -m "not slow"

bench: $(BIN)/activate
	$(BIN)/python -m benchmarks

lint: $(BIN)/activate
	$(BIN)/ruff check adapt tests hydra_plugins pipelines benchmarks

mlflow-ui: $(BIN)/activate
	$(BIN)/mlflow ui --backend-store-uri sqlite:///$(or $(ADAPT_HOME),$(CURDIR))/mlflow.db --host 127.0.0.1 --port 5000

# a real tracking server (SQLite backend, or MLFLOW_BACKEND=postgresql://... from `make postgres`,
# + artifact folder under mlflow-server/); then
#   export MLFLOW_TRACKING_URI=http://127.0.0.1:$(MLFLOW_PORT)
MLFLOW_PORT ?= 5000
MLFLOW_BACKEND ?= sqlite:///$(CURDIR)/mlflow-server/mlflow.db
mlflow-server: $(BIN)/activate
	mkdir -p $(CURDIR)/mlflow-server/artifacts
	$(BIN)/mlflow server --host 127.0.0.1 --port $(MLFLOW_PORT) \
		--backend-store-uri '$(MLFLOW_BACKEND)' \
		--artifacts-destination $(CURDIR)/mlflow-server/artifacts

# a local PostgreSQL (studies, MLflow backend) in postgres/, in the foreground: its socket
# trusts this OS user only, TCP on 127.0.0.1 asks for a password (README, "Several machines")
PG_PORT ?= 5432
postgres: $(BIN)/activate
	$(BIN)/python -m adapt.local_servers postgres --dir $(or $(ADAPT_HOME),$(CURDIR))/postgres --port $(PG_PORT)

clean-venv:
	rm -rf $(VENV)
