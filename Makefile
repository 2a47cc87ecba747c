# The README's two commands: `make demo` (set up, build, run the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RESULTS ?= results

.PHONY: demo test bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,parquet,cluster]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/twolink build
	$(BIN)/twolink validate
	$(BIN)/twolink compare --out $(RESULTS)

test: $(BIN)/.installed
	$(BIN)/python -m pytest -q

bench: $(BIN)/.installed
	mkdir -p $(RESULTS)
	$(BIN)/twolink bench --json $(RESULTS)/bench.json
	$(BIN)/python benchmarks/bench_plant.py
	$(BIN)/python benchmarks/bench_controller.py
	$(BIN)/python benchmarks/bench_qp.py
	$(BIN)/python benchmarks/bench_cosim.py

clean:
	rm -rf $(VENV) $(RESULTS) fmus/*.fmu
