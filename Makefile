# Catch Motion. Every target installs what it needs (make setup) on first use.
PYTHON ?= python3.11
# Python 3.13 for the Blender 5.3 tests: python3.13 on the PATH, else a pyenv 3.13 install.
PYTHON313 ?= $(shell for p in python3.13 $$HOME/.pyenv/versions/3.13*/bin/python3.13; do \
                 "$$p" -c "" 2>/dev/null && { echo "$$p"; break; }; done)
VENV   := .venv
VENV42 := .venv42
VENV53 := .venv53
PY     := $(VENV)/bin/python
PY42   := $(VENV42)/bin/python
PY53   := $(VENV53)/bin/python
ARGS   ?=

.PHONY: setup setup-42 setup-53 setup-docs demo test test-core test-blender test-blender-42 test-blender-53 bench policy extension blender results figures clean

setup: $(VENV)/.installed
$(VENV)/.installed: requirements/bpy50.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r requirements/bpy50.txt
	touch $@

setup-42: $(VENV42)/.installed
$(VENV42)/.installed: requirements/bpy42.txt
	$(PYTHON) -m venv $(VENV42)
	$(VENV42)/bin/pip install --quiet --disable-pip-version-check -r requirements/bpy42.txt
	touch $@

setup-53: $(VENV53)/.installed
$(VENV53)/.installed: requirements/bpy53.txt
	@test -n "$(PYTHON313)" || { echo "make: the Blender 5.3 tests need Python 3.13 (python3.13 not found; set PYTHON313=/path/to/python3.13)" >&2; exit 1; }
	$(PYTHON313) -m venv $(VENV53)
	$(VENV53)/bin/pip install --quiet --disable-pip-version-check -r requirements/bpy53.txt
	touch $@

# matplotlib for the docs' charts (tools/figures/, tools/results.py), never part of the extension; the
# constraint keeps numpy at its pinned version.
setup-docs: $(VENV)/.docs-installed
$(VENV)/.docs-installed: requirements/docs.txt
	@test -f $(VENV)/.installed || $(MAKE) setup
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r requirements/docs.txt -c requirements/bpy50.txt
	touch $@

demo: setup
	$(PY) tools/blender_cli.py demo --out out

test: test-core test-blender test-blender-42 test-blender-53

test-core: setup
	$(PY) -m pytest -q tests --ignore=tests/blender

test-blender: setup
	$(PY) -m pytest -q tests/blender

test-blender-42: setup-42
	$(PY42) -m pytest -q tests/blender

test-blender-53: setup-53
	$(PY53) -m pytest -q tests/blender

bench: setup
	$(PY) -m sim_core bench --json
	$(PY) tools/blender_cli.py bench --json

# The bundled timing policy, retrained bit for bit from its inputs (python -m sim_core policy --check says
# when they changed); the same bytes with any number of workers.
policy: setup
	$(PY) -m sim_core train --episodes 600 --seed 1 --jobs 2 --out rigs/policies/default.npz

# One zip per platform in dist/ (catch_motion-0.1.0-linux_x64.zip, ...), built with Blender's own
# blender_ext.py from the bpy package; the pinned mujoco_core wheels are fetched into wheels/ first.
extension: setup
	$(PY) tools/build_extension.py --output-dir dist

blender: setup
	$(PY) tools/blender_cli.py $(ARGS)

# docs/results.md, the README's figures table and docs/policy.md's table from the commands' JSON
# (cached in out/results/ per commit of the product code; ARGS="--only NAME" runs one again,
# ARGS="--quick" checks the script without touching the docs; about 15-20 minutes on 2 free cores).
results: setup-docs
	$(PY) tools/results.py --jobs 2 $(ARGS)

# The timing policy's charts (docs/img/policy_*.png) from a training run of the current code.
FIGURES := out/figures
figures: setup-docs
	@mkdir -p $(FIGURES)
	test -f $(FIGURES)/train_log.json || $(PY) -m sim_core train --episodes 600 --seed 1 --jobs 2 --quiet \
		--out $(FIGURES)/policy.npz --log $(FIGURES)/train_log.json
	$(PY) tools/figures/policy_charts.py --log $(FIGURES)/train_log.json --policy rigs/policies/default.npz \
		--out docs/img --trial-seed 31337

clean:
	rm -rf out dist wheels .pytest_cache
