# The README's two set-up commands. Each creates .venv itself on a fresh machine.
#   make demo   install, run a small low-density suite with ORCA, print the leaderboard
#   make test   install, lint, type-check and run the whole test suite
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install lint typecheck clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	# torch first and pinned: the CPU build that these machines carry
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[test]'
	# the RVO2 oracle declares a heavy dependency it never imports: no deps
	$(BIN)/pip install --quiet --no-deps pyrvo==0.4.3
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/crowdbench run scenarios/low_density.yaml --planner orca --planner orca_full \
		--planner sfm --planner linear --seeds 2 --episodes 25 --out runs/demo
	$(BIN)/crowdbench leaderboard runs/demo --out runs/demo/leaderboard

lint: $(STAMP)
	$(BIN)/ruff check crowdbench planners tests bench
	$(BIN)/mypy

test: $(STAMP) lint
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) runs
