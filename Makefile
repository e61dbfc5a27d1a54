# Catch Motion. Every target installs what it needs (make setup) on first use.
PYTHON ?= python3.11
VENV   := .venv
VENV42 := .venv42
PY     := $(VENV)/bin/python
PY42   := $(VENV42)/bin/python
ARGS   ?=

.PHONY: setup setup-42 demo test test-core test-blender test-blender-42 bench extension blender clean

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

demo: setup
	$(PY) tools/blender_cli.py demo --out out

test: test-core test-blender test-blender-42

test-core: setup
	$(PY) -m pytest -q tests --ignore=tests/blender

test-blender: setup
	$(PY) -m pytest -q tests/blender

test-blender-42: setup-42
	$(PY42) -m pytest -q tests/blender

bench: setup
	$(PY) -m sim_core bench --json
	$(PY) tools/blender_cli.py bench --json

# One zip per platform in dist/ (catch_motion-0.1.0-linux_x64.zip, ...), built with Blender's own
# blender_ext.py from the bpy package; the pinned mujoco_core wheels are fetched into wheels/ first.
extension: setup
	$(PY) tools/build_extension.py --output-dir dist

blender: setup
	$(PY) tools/blender_cli.py $(ARGS)

clean:
	rm -rf out dist wheels .pytest_cache
