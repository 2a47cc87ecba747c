# The README's two commands: `make demo` (set up, build, run the main job) and `make test`.
PYTHON ?= python3
# The venv installs the versions pinned in constraints.txt (`make lock` refreshes it). CONSTRAINTS= (empty)
# installs the newest versions pyproject.toml's bounds allow, into a venv of its own: make test CONSTRAINTS=
CONSTRAINTS ?= constraints.txt
VENV ?= $(if $(CONSTRAINTS),.venv,.venv-newest)
BIN := $(VENV)/bin
RESULTS ?= results
EXTRAS := test,cluster,docs,notebook
PIP_INSTALL = $(BIN)/python -m pip install --quiet $(if $(CONSTRAINTS),--constraint $(CONSTRAINTS))

# The public API's modules whose docstring examples make doctest runs.
PUBLIC_MODULES := orchestrator/api/runs.py orchestrator/api/fmus.py orchestrator/cosim/master.py controller_fmu/core.py controller_fmu/reference.py \
                  plant_fmu/plant.py plant_fmu/model.py

.PHONY: demo test bench mutate mutate-c clean docs doctest typecheck

$(BIN)/.installed: pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(PIP_INSTALL) -e '.[$(EXTRAS)]'
	touch $@

# constraints.txt: every package of a fresh venv with every extra, at the newest versions the bounds allow
# (pip freeze, without the project itself). Commit it after `make test` passed on it.
LOCK_VENV := build/lock-venv
.PHONY: lock
lock:
	rm -rf $(LOCK_VENV)
	$(PYTHON) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(LOCK_VENV)/bin/python -m pip install --quiet -e '.[$(EXTRAS),mutation]'
	{ echo "# The versions make and CI install (pip --constraint); written by 'make lock' on Python" \
	       "$$($(LOCK_VENV)/bin/python -c 'import platform; print(platform.python_version())')."; \
	  $(LOCK_VENV)/bin/python -m pip freeze --exclude-editable; } > constraints.txt.new
	mv constraints.txt.new constraints.txt
	rm -rf $(LOCK_VENV)

demo: $(BIN)/.installed
	$(BIN)/twolink build
	$(BIN)/twolink validate
	$(BIN)/twolink compare --out $(RESULTS)

test: $(BIN)/.installed doctest typecheck docs
	$(BIN)/python -m pytest -q

# The manual (docs/reference/: the API from the docstrings, the CLI and the FMUs' variables generated from
# the code) into build/docs/; any warning (a broken reference, a public name without a docstring or with
# parameters it does not document, an option without help) fails it. -E: read every page anew, the generated
# ones come from code Sphinx does not watch.
docs: $(BIN)/.installed
	$(BIN)/python -m sphinx -E -W --keep-going -q -b html docs/reference build/docs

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
	$(PIP_INSTALL) -e '.[$(EXTRAS),mutation]'
	touch $@

mutate: $(BIN)/.mutmut
	TWOLINK_NATIVE=0 $(BIN)/mutmut run --max-children $(CHILDREN) $(MUTANTS) > mutants-run.log 2>&1 || (tail -c 2000 mutants-run.log; false)
	$(BIN)/python tools/mutation_scores.py

# A text-mutation pass over every C file of native/ (tools/mutate_c.py, survivors in docs/mutation.md), each mutant
# built into the standalone FMUs (and the compiled steps' library) and the tests that build them run: not part of
# `make test` or CI. C_SAMPLE=N runs N mutants drawn at random (0: all, about 2,200, days); C_SEED picks them.
C_SAMPLE ?= 0
C_SEED ?= 0

mutate-c: $(BIN)/.installed
	$(BIN)/python tools/mutate_c.py --sample $(C_SAMPLE) --seed $(C_SEED)

clean:
	rm -rf $(VENV) $(RESULTS) fmus/*.fmu mutants mutants-run.log mutants-c.jsonl
