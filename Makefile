# Every target builds .venv from the pinned constraints first when it is missing.
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: install run test test-all bench lint clean

$(STAMP): pyproject.toml constraints.txt
	@command -v $(PY) >/dev/null 2>&1 || { echo "error: $(PY) not found (mascot needs Python 3.11)"; exit 2; }
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test,dask]'
	@touch $(STAMP)

install: $(STAMP)

# The tests also run the extras that come as plain wheels (crazyflow's jax and mujoco,
# rosbags, zenoh).
TEST_STAMP := $(VENV)/.installed-test
$(TEST_STAMP): $(STAMP)
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test,dask,crazyflow,ros,zenoh]'
	@touch $(TEST_STAMP)

run: $(STAMP)
	$(BIN)/mascot run experiments/ch4_sine_n5.toml --out out/ch4_sine_n5

test: $(TEST_STAMP)
	$(BIN)/python -m pytest -n 2 -m "not slow" -q

test-all: $(TEST_STAMP)
	$(BIN)/python -m pytest -n 2 -q

bench: $(STAMP)
	$(BIN)/mascot bench

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests
	$(BIN)/lint-imports

clean:
	rm -rf $(VENV) out
