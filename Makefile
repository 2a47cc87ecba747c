# The README's two commands: `make demo` (set up, build, run the main job) and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RESULTS ?= results

# The public API's modules whose docstring examples make doctest runs.
PUBLIC_MODULES := orchestrator/api.py orchestrator/cosim/master.py controller_fmu/core.py controller_fmu/reference.py \
                  plant_fmu/plant.py plant_fmu/model.py

.PHONY: demo test bench mutate clean docs doctest typecheck

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,cluster,docs]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/twolink build
	$(BIN)/twolink validate
	$(BIN)/twolink compare --out $(RESULTS)

test: $(BIN)/.installed doctest typecheck docs
	$(BIN)/python -m pytest -q

# The API reference from the docstrings into build/docs/; any warning (a broken reference, a public name
# without a docstring or with parameters it does not document) fails it.
docs: $(BIN)/.installed
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs/reference build/docs

doctest: $(BIN)/.installed
	$(BIN)/python -m pytest -q -p no:cacheprovider --doctest-modules $(PUBLIC_MODULES)

typecheck: $(BIN)/.installed
	$(BIN)/python -m mypy

bench: $(BIN)/.installed
	mkdir -p $(RESULTS)
	$(BIN)/twolink bench --json $(RESULTS)/bench.json
	$(BIN)/python benchmarks/bench_plant.py
	$(BIN)/python benchmarks/bench_controller.py
	$(BIN)/python benchmarks/bench_qp.py
	$(BIN)/python benchmarks/bench_cosim.py

# Mutation testing with mutmut (settings in setup.cfg, survivors in docs/mutation.md): not part of `make test`
# or CI. MUTANTS picks some by name, e.g. make mutate MUTANTS='controller_fmu.mappings.*'; CHILDREN workers.
# TWOLINK_NATIVE=0: the plant's Python Runge-Kutta step runs (the one mutated), not the compiled one.
MUTANTS ?=
CHILDREN ?= 2

$(BIN)/.mutmut: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -e '.[test,cluster,docs,mutation]'
	touch $@

mutate: $(BIN)/.mutmut
	TWOLINK_NATIVE=0 $(BIN)/mutmut run --max-children $(CHILDREN) $(MUTANTS) > mutants-run.log 2>&1 || (tail -c 2000 mutants-run.log; false)
	$(BIN)/python tools/mutation_scores.py

clean:
	rm -rf $(VENV) $(RESULTS) fmus/*.fmu mutants mutants-run.log
