# Set-up and everyday commands. `make demo` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# The extras the guides' commands use (README.md, docs/*.md; tests/test_makefile_extras.py checks
# it). Add `bench` (pink, mink, MuJoCo) for the peer rows of `stereotrack bench` and report
# section 8: make demo EXTRAS=test,view,teleop,record,calibrate,remote,video,surface,study,ros2,bench
EXTRAS ?= test,view,teleop,record,calibrate,remote,video,surface,study,ros2
comma := ,
STAMP := $(VENV)/.installed-$(subst $(comma),-,$(EXTRAS))

.PHONY: demo test lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[$(EXTRAS)]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/stereotrack demo --out out

# two workers (pytest-xdist), each test file on one of them: the suite in about half the time
# on two cores; a file's tests share its fixtures. Then the tests marked `alone`, by themselves
# (the short soak: a whole cell in real time, with its faults; it wants the cores to itself).
# `pytest tests/FILE.py` runs one file alone. tests/test_ros2_rclpy.py makes .venv-ros2-jazzy and
# .venv-ros2-kilted once (ROS 2 wheels from PyPI, about 250 MB each; it skips without them).
test: $(STAMP)
	$(PY) -m ruff check src tests
	$(PY) -m pytest -n 2 --dist loadfile -m "not alone"
	$(PY) -m pytest -m alone

lint: $(STAMP)
	$(PY) -m ruff check src tests
	$(PY) -m ruff format --check src tests

clean:
	rm -rf $(VENV) .venv-ros2-* out build src/*.egg-info
