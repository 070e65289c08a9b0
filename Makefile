# railseg: `make test` and `make demo` set everything up from scratch on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.railseg-installed
DEMO   ?= demo_out

.PHONY: setup sysdeps test lint demo bench clean

setup: sysdeps $(STAMP)

# open3d imports only where the system library libusb-1.0 is present.
sysdeps:
	@if ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		echo "installing libusb-1.0-0 (needed by open3d)"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0; \
	else \
		echo "open3d needs the system library libusb-1.0: run 'sudo apt-get install -y libusb-1.0-0'"; \
	fi

# torch first and pinned (the CPU wheel lies on disk); then the package with its dev extra.
$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "railseg needs Python >= 3.11")'
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check torch==2.13.0
	$(PY) -m pip install -q --disable-pip-version-check -e '.[dev]'
	@touch $(STAMP)

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: lint
	$(VENV)/bin/pytest -n 2  # both cores (pytest-xdist): the suite takes about half as long

demo: setup
	$(PY) -m demo --out $(DEMO)

bench: setup
	$(PY) -m bench.speed.las_io

clean:
	rm -rf $(DEMO) .pytest_cache build *.egg-info
