# The README's two commands: `make demo` (set up, build, run the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RESULTS ?= results

.PHONY: demo test bench mutate clean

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
	$(BIN)/python benchmarks/bench_plant.py
	$(BIN)/python benchmarks/bench_controller.py
	$(BIN)/python benchmarks/bench_qp.py
	$(BIN)/python benchmarks/bench_cosim.py

# Mutation testing with mutmut (settings in setup.cfg, survivors in docs/mutation.md): not part of `make test`
# or CI. MUTANTS picks some by name, e.g. make mutate MUTANTS='controller_fmu.mappings.*'; CHILDREN workers.
MUTANTS ?=
CHILDREN ?= 2

$(BIN)/.mutmut: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -e '.[test,parquet,cluster,mutation]'
	touch $@

mutate: $(BIN)/.mutmut
	$(BIN)/mutmut run --max-children $(CHILDREN) $(MUTANTS) > mutants-run.log 2>&1 || (tail -c 2000 mutants-run.log; false)
	$(BIN)/python tools/mutation_scores.py

clean:
	rm -rf $(VENV) $(RESULTS) fmus/*.fmu mutants mutants-run.log
