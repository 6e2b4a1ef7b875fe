# make demo  - create .venv, install, run the demo case and write its figures
# make demo-terrain - a debris flow down a synthetic torrent DEM, with its hazard maps
# make test  - create .venv, install, run the test suite
# make bench - the speed benchmark (debrismps bench)
# make validate - all validation cases with figures (debrismps validate)
# make reproduce - the paper's three cases at its resolution, compared with its figures

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# One numba cache for the checkout: compiled kernels are reused between commands.
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache

.PHONY: install demo demo-terrain test bench validate reproduce clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

# The demo: the paper's flume with water (case b), coarse (d0 = 10 mm), 1 s of flow.
demo: $(STAMP)
	$(BIN)/debrismps run examples/flume_water.toml --out demo_output --force --d0 0.01 --end-time 1.0
	@echo "Figures: demo_output/planview.png, profiles.png, timeseries.png, side_view.png;" \
	      "ParaView: open demo_output/particles.pvd"

# The terrain demo: 3000 m^3 released at the head of a synthetic torrent (a GeoTIFF), d0 = 1 m,
# 60 s of flow (7 minutes on two cores); the hazard maps are GeoTIFFs in demo_terrain/maps/.
demo-terrain: $(STAMP)
	$(BIN)/debrismps run examples/terrain_torrent.toml --out demo_terrain --force
	@echo "Maps: demo_terrain/maps/*.tif (the DEM's CRS), demo_terrain/maps.png;" \
	      "ParaView: open demo_terrain/particles.pvd"

# One worker per core; the modules whose tests share an expensive fixture each keep to one
# worker (their xdist_group). `make test PYTEST_WORKERS=0` runs the suite in one process.
PYTEST_WORKERS ?= auto
test: $(STAMP)
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup

bench: $(STAMP)
	$(BIN)/debrismps bench

validate: $(STAMP)
	$(BIN)/debrismps validate --out validation_output --force

# About an hour on two cores; the same command continues an interrupted series.
reproduce: $(STAMP)
	$(BIN)/debrismps reproduce --out reproduction_output

clean:
	rm -rf $(VENV) .numba_cache demo_output demo_terrain validation_output reproduction_output
