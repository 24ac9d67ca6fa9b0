# srrr-pin: two commands set everything up on a fresh machine.
#   make demo   create .venv, install srrr-pin, run the main job on bundled data
#   make test   install the test needs (Debian packages too, when root) and run the suite

PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
DEB_PACKAGES = libblas3 liblapack3 chromium
OUT    ?= out

.PHONY: demo test test-properties install install-test system-deps lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# pyproject.toml declares compatible ranges; constraints.txt pins the exact set the suite last passed with
install: $(BIN)/python
	$(BIN)/pip install -q -c constraints.txt -e .

install-test: install system-deps
	$(BIN)/pip install -q -c constraints.txt -e '.[test]'

# Debian packages: OpenSeesPy needs BLAS/LAPACK; the browser test needs chromium.
system-deps:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	if [ "$$(id -u)" = 0 ]; then \
		echo "installing Debian packages:$$missing"; \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$missing >/dev/null 2>&1 || \
		{ apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $$missing >/dev/null; }; \
	else \
		echo "missing Debian packages:$$missing"; \
		echo "install them with: sudo apt-get install -y$$missing"; exit 1; \
	fi

demo: install
	mkdir -p $(OUT)
	$(BIN)/srrr-pin modes --pose paper1
	$(BIN)/srrr-pin modes --pose paper2
	$(BIN)/srrr-pin modes --poses srrr_pin/data/demo_poses.csv --out $(OUT)/demo_freqs.csv
	$(BIN)/srrr-pin map --pose paper1 --out $(OUT)/map_paper1
	$(BIN)/srrr-pin calibrate srrr_pin/data/example_lab/train --out $(OUT)/example_lab
	$(BIN)/srrr-pin validate --model $(OUT)/example_lab/model.json \
		--poses srrr_pin/data/example_lab/heldout/poses.csv --modes srrr_pin/data/example_lab/truth_heldout.csv
	$(BIN)/srrr-pin identify srrr_pin/data/example_frf/train --out $(OUT)/example_frf_modes --no-pictures
	$(BIN)/srrr-pin calibrate srrr_pin/data/example_frf/train --out $(OUT)/example_frf --no-identification-pictures
	$(BIN)/srrr-pin validate --model $(OUT)/example_frf/model.json \
		--poses srrr_pin/data/example_frf/heldout/poses.csv --modes srrr_pin/data/example_frf/truth_heldout.csv \
		--sensors srrr_pin/data/example_frf/train/sensors.csv --ref p1:z --out $(OUT)/example_frf_heldout

test: install-test
	$(BIN)/ruff check srrr_pin tests bench notebooks
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -n 2 --dist worksteal

# the property tests of every reader (tests/io/test_reader_properties.py) with 20 times their examples
test-properties: install-test
	SRRR_PIN_PROPERTY_EXAMPLES=20x OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
		$(BIN)/python -m pytest -rP tests/io/test_reader_properties.py

lint: install-test
	$(BIN)/ruff check srrr_pin tests bench notebooks

bench: install-test
	$(BIN)/python bench/run.py
	$(BIN)/python bench/calibration.py
	$(BIN)/python bench/plan.py
	$(BIN)/python bench/optimize.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache *.egg-info
