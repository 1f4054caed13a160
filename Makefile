# Two commands do everything: `make run` and `make test` (each installs what is missing first).
# The compiled stack comes from Debian packages; pip installs only this project, --no-deps, into a
# venv that sees the system site packages.

PYTHON  := /usr/bin/python3
VENV    ?= .venv
VPY     := $(VENV)/bin/python
DEB_PACKAGES := python3-dolfinx-real python3-gmsh python3-scipy python3-numba python3-pytest \
                python3-matplotlib python3-tqdm python3-meshio python3-venv python3-setuptools \
                python3-pip python3-pyflakes python3-hypothesis openmpi-bin libopenblas0-serial
PYTEST_ARGS ?=

# Open MPI refuses root unless told; the chroot and CI run as root.
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export OMPI_MCA_rmaps_base_oversubscribe := 1
export OMP_NUM_THREADS ?= 1

.PHONY: install lint run test test-fast test-debian13 test-debian12 test-other-release clean print-deb-packages

install: $(VENV)/.installed
	@scripts/ensure-debian-packages.sh $(DEB_PACKAGES)

$(VENV)/.installed: pyproject.toml
	@scripts/ensure-debian-packages.sh $(DEB_PACKAGES)
	$(PYTHON) -m venv --system-site-packages $(VENV)
	$(VPY) -m pip install -q --no-deps --no-build-isolation -e .
	@touch $@

run: install
	$(VENV)/bin/biofilm run

# pyflakes (Debian's python3-pyflakes on both releases): unused imports and names, undefined names.
LINTED := biofilm continuum agents meshes studies benchmarks tests

lint: install
	$(VPY) -m pyflakes $(LINTED)

test: install lint
	$(VPY) -m pytest -q $(PYTEST_ARGS)

test-fast: install
	$(VPY) -m pytest -q -m "not slow" $(PYTEST_ARGS)

# The same suite in a chroot of the other Debian release (built once under .cache/, git-ignored).
test-debian13:
	scripts/chroot-test.sh trixie

test-debian12:
	scripts/chroot-test.sh bookworm

test-other-release:
	@if grep -q '^12' /etc/debian_version; then $(MAKE) test-debian13; else $(MAKE) test-debian12; fi

# The one package list, read by scripts/chroot-test.sh.
print-deb-packages:
	@echo $(DEB_PACKAGES)

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info biofilm/__pycache__/numba-*
