# Set-up and checks. `make demo` and `make test` do everything on a fresh machine.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv demo test test-host test-vm test-systemd lint
.DEFAULT_GOAL := venv   # plain `make`: the .venv with torque-observer in .venv/bin

# setup.py compiles the observer package, model.py and the daemon's per-frame modules (e2e.py,
# decoding.py, encoding.py, plausibility.py, inputs.py, runtime.py: torque_observer/compiled.py)
# with mypyc into the source tree (an editable install), so an edit of them rebuilds too;
# TORQUE_OBSERVER_PURE=1 make venv skips compiling. setup.py falls back to pure Python when the
# build fails, with a warning that pip -q hides: where the machine can compile (EXPECT_COMPILED
# below) a pure result is built once more, verbosely, so the reason shows
COMPILED_OK = $(PY) -c "import importlib, sys; from torque_observer import compiled as c; \
	sys.exit(not all(c.is_compiled(importlib.import_module(m)) for m in c.GROUP))"
$(STAMP): pyproject.toml setup.py src/torque_observer/compiled.py src/torque_observer/model.py \
		$(wildcard src/torque_observer/observer/*.py) src/torque_observer/e2e.py \
		src/torque_observer/plausibility.py src/torque_observer/inputs.py \
		src/torque_observer/runtime.py src/torque_observer/decoding.py \
		src/torque_observer/encoding.py
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e '.[test]'
	@if [ "$(EXPECT_COMPILED)" = 1 ] && ! $(COMPILED_OK); then \
		echo "make venv: the observer was installed as pure Python where it should compile;" \
			"building it again, its output in out/venv-build.log"; \
		mkdir -p out; \
		$(VENV)/bin/pip install -v --no-deps -e . > out/venv-build.log 2>&1; \
		grep "torque-observer:" out/venv-build.log || true; \
		$(COMPILED_OK) || echo "make venv: still pure Python (see out/venv-build.log)"; \
	fi
	touch $@

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/torque-observer demo --config config/simulated-car.yaml

# every suite runs even when an earlier one fails; one summary line, then fail if any failed
# (so `make test` and `make -k test` behave the same)
SUITES := test-host test-vm test-systemd
test: $(STAMP)
	@summary=; failed=0; \
	for s in $(SUITES); do \
		if $(MAKE) --no-print-directory $$s; then summary="$$summary $$s=pass"; \
		else summary="$$summary $$s=FAIL"; failed=1; fi; \
	done; \
	echo "make test:$$summary"; exit $$failed

# the real-SocketCAN tests, in a QEMU guest with vcan0 (tools/vcan-vm, docs/vm.md); one boot
test-vm: $(STAMP)
	tools/vcan-vm --venv $(VENV) --timeout 900 --pytest -v -m vcan tests/vcan

# the service under systemd as PID 1 in the guest, deployed by docs/deploy.md's own steps
# (step 1, the wheels, runs here: the guest has no network); one boot
test-systemd: $(STAMP)
	$(PY) tests/systemd/deploydoc.py deploy-build | sh -eu
	tools/vcan-vm --systemd --venv $(VENV) --results out/vcan-vm-systemd --timeout 1500 \
		--pytest -v -m systemd tests/systemd

# tests/test_compiled.py insists on the compiled observer where the build can compile (a C
# compiler and Python.h; .ci/run installs both) unless the venv was made pure
CAN_COMPILE := $(shell command -v cc >/dev/null 2>&1 && python3 -c "import os, sys, sysconfig; \
	sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h')))" \
	2>/dev/null && echo 1 || echo 0)
EXPECT_COMPILED ?= $(if $(filter-out 0,$(TORQUE_OBSERVER_PURE)),0,$(CAN_COMPILE))
test-host: $(STAMP)
	TORQUE_OBSERVER_EXPECT_COMPILED=$(EXPECT_COMPILED) $(PY) -m pytest -m "not vcan and not systemd"

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests tools
	$(VENV)/bin/mypy
