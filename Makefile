# The README's two set-up commands. Each creates .venv itself on a fresh machine.
#   make demo   install, run a small low-density suite with ORCA, print the leaderboard
#   make test   install, lint, type-check and run the whole test suite
# For contributors (CONTRIBUTING.md): make lint, make test-fast, make test-deps.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast test-deps install lint leaderboards clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	# torch first and pinned: the CPU build that these machines carry
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[test,ray]'
	# numba's on-disk kernels name their module: a rename of a package must not load stale ones
	find crowdbench planners -name '*.nb[ic]' -delete
	# the RVO2 oracle declares a heavy dependency it never imports: no deps
	$(BIN)/pip install --quiet --no-deps pyrvo==0.4.3
	touch $(STAMP)

# Opt-in, never a dependency of another target: the system packages that two tests need
# (Chromium and its driver for the leaderboard page, ffmpeg for MP4 animations). Without them
# those tests are skipped and say why.
test-deps:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null \
		&& command -v ffmpeg >/dev/null; then echo "chromium, chromedriver and ffmpeg are here"; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends chromium chromium-driver ffmpeg >/dev/null; \
	else echo "installing chromium, chromium-driver and ffmpeg needs root and apt-get" >&2; \
		exit 1; fi

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/crowdbench run scenarios/low_density.yaml --planner orca --planner orca_full \
		--planner sfm --planner linear --seeds 2 --episodes 25 --out runs/demo
	$(BIN)/crowdbench leaderboard runs/demo --out runs/demo/leaderboard

# the published protocol (10 seeds x 500 episodes) for the model-based baselines (crowdsim_sf:
# CrowdSim's own social force robot, the "SF" of papers built on CrowdNav)
BASELINES := --planner orca --planner orca_full --planner sfm --planner crowdsim_sf --planner linear
SUITES := low_density high_density square_crossing corridor bottleneck obstacle_field \
	multi_robot randomized_humans low_density_crowdsim high_density_crowdsim
# the learned baselines whose checkpoints ship (planners/checkpoints/NAME_DENSITY.pt), each
# tested on both densities (docs/definitions.md §6: train low / test high measures generalisation)
CHECKPOINTS := $(sort $(wildcard planners/checkpoints/*.pt))
LEARNED := $(foreach f,$(CHECKPOINTS),--planner \
	$(shell b=$$(basename $(f) .pt); echo "$${b%_*}:density=$${b##*_}"))
# the figure: ORCA, SFM and each learned planner (its high-density policy where it ships)
FIGURE := --planner orca --planner sfm $(foreach p,intention_gru intention_gru_traj,\
	$(if $(filter %/$(p)_high.pt,$(CHECKPOINTS)),--planner '$(p)(density=high)',\
	$(if $(filter %/$(p)_low.pt,$(CHECKPOINTS)),--planner '$(p)(density=low)')))
leaderboards: $(STAMP)
	for s in $(SUITES); do \
		case $$s in low_density*|high_density*) extra="$(LEARNED)";; *) extra="";; esac; \
		$(BIN)/crowdbench run scenarios/$$s.yaml $(BASELINES) $$extra \
			--out runs/leaderboards/$$s || exit 1; \
	done
	$(BIN)/crowdbench run scenarios/orca_sweep.yaml --out runs/leaderboards/orca_sweep
	$(BIN)/crowdbench leaderboard runs/leaderboards --out leaderboards --quiet
	$(BIN)/crowdbench render runs/leaderboards/high_density --episode 0:7 $(FIGURE) \
		--out leaderboards/high_density_episode.png

LINTED := crowdbench planners tests bench training scenarios build_hooks.py
lint: $(STAMP)
	$(BIN)/ruff check $(LINTED)
	$(BIN)/ruff format --check $(LINTED)
	$(BIN)/mypy

# pytest exits 5 when it collected no test: that is a failure of ours, not a pass
PYTEST_NO_TESTS_FAILS = rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest collected no tests" >&2; \
	exit 1; fi; exit $$rc

# everything, slow tests included (Ray cluster, training runs, browser, kill/soak, wheel build)
test: $(STAMP) lint
	$(BIN)/python -m pytest -q; $(PYTEST_NO_TESTS_FAILS)

# the tests not marked slow: the loop while working (under 2 minutes on 2 cores)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"; $(PYTEST_NO_TESTS_FAILS)

clean:
	rm -rf $(VENV) runs
