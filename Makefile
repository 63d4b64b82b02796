# The two commands of the README: `make demo` and `make test`. Both create .venv when needed.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test install urdf clean browser urdfdom

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,peers]"
	$(PY) -c "import pinocchio, placo, qpsolvers, proxsuite, mujoco, meshcat, numpy; import calfarm_kin.urdf as u; u.example_robot_data_share()"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/calfarm info
	$(VENV)/bin/calfarm workspace --out out/workspace

# The viewer tests drive Debian's chromium (playwright never downloads a browser of its own).
browser:
	command -v chromium >/dev/null || (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium)

# The export tests parse the exported URDF with urdfdom's check_urdf (Debian's liburdfdom-tools).
urdfdom:
	command -v check_urdf >/dev/null || (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y liburdfdom-tools)

test: $(STAMP) browser urdfdom
	$(PY) -m pytest -q

urdf: $(STAMP)
	$(VENV)/bin/calfarm urdf

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
