# Pulmo: one command per job. `make demo` and `make test` install and build what they need.
#   make deps        install the Debian packages that are missing (as root, or with sudo)
#   make build       configure and build (Release) into build/
#   make test        ctest labels unit, golden, mpi, e2e (under 30 minutes on 2 cores)
#   make validate    ctest label validation: the long verification runs, each prints its figure
#                    (budget: about 8 hours on 2 cores; Full FSI 17 min per case, Womersley 35 min
#                    (64 sharing the cores), its inlet table 6 min, the events' time-step study
#                    75 min (its 0.1 ms run about an hour), the held-out cases 12 min plus 30 for
#                    patient-a at thesis resolution, the inlet treatments at thesis resolution
#                    15 min, the outlets on the tree 15 min, the two-way coupling on patient-a
#                    about 50 min: its 0.1 ms run 27 min, the adaptive steps against the fixed
#                    step on patient-a at thesis resolution about 2.5 hours, its Full FSI part
#                    80 min with two 0.1 ms runs of 16-18 min, and the Full FSI preset held out
#                    on patient-b 15 min, its 0.1 ms run 11 min)
#   make bench       benchmarks, report in tests/bench/report.md
#   make demo        the whole pipeline on the synthetic patient-a, demo resolution
#   make golden-update STAGE=surface CASE=tube   the only writer of golden expected files
#   make patient CASE=DIR [RES=demo|thesis] [NP=2]   a case through every stage, into runs/<case>/<RES>/
#   make <stage> CASE=DIR [RES=...]                   one stage (and what it needs): circulation,
#        surface, tetmesh, tet2hex, valve-place, valve-open, fsi, post
#   make trial|cycle CASE=DIR [RES=...]   Scenario Trial (thesis 4.3) / a full beat (TAWSS, OSI)
#   make sweep [SWEEP3D=1]   0D Table 4.1 study (3D on-off runs with SWEEP3D=1: hours)
#   make calibrate           0D pulmo-thesis calibration against its targets
#   make calibrate-valve CASE=DIR   Full FSI valve parameters (thesis 4.4), resumable 3D runs
BUILD ?= build
JOBS ?= 2
CTEST_JOBS ?= 2
export OMPI_ALLOW_RUN_AS_ROOT = 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM = 1
export OMPI_MCA_rmaps_base_oversubscribe = 1

.PHONY: deps build test validate validation-report bench demo golden-update clean configure
STAGE_TARGETS := patient circulation surface tetmesh tet2hex valve-place valve-open fsi post \
                 trial cycle sweep calibrate calibrate-valve
.PHONY: $(STAGE_TARGETS)
CASE ?= data/cases/patient-a
RES ?= demo
NP ?= 2
# VALVE=full-fsi: the valve ODE in the fsi stage; SWEEP3D=1: make sweep adds the 3D runs;
# RUNS=DIR: where runs/<case>/<RES>/ goes.
STAGE_VARS := $(foreach v,VALVE SWEEP3D RUNS CALIBRATE_FLAGS FSI_FLAGS,$(if $($(v)),$(v)='$($(v))'))

deps:
	@bash pipeline/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

configure: $(BUILD)/CMakeCache.txt

build: deps configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest -L 'unit|golden|mpi|e2e' -j $(CTEST_JOBS) --output-on-failure

validate: build
	cd $(BUILD) && ctest -L validation --output-on-failure -V; status=$$?; \
	  python3 $(CURDIR)/tests/validation/report.py $(CURDIR)/$(BUILD) $(CURDIR)/tests/validation; exit $$status

validation-report:
	python3 tests/validation/report.py $(BUILD) tests/validation

bench: build
	bash tests/bench/run-bench.sh $(BUILD)

demo: build
	bash pipeline/demo.sh $(BUILD)

golden-update: build
	@test -n "$(STAGE)" -a -n "$(CASE)" || { echo "usage: make golden-update STAGE=<stage> CASE=<case>"; exit 1; }
	bash tests/golden/run-golden.sh update $(STAGE) $(CURDIR)/tests/golden/$(STAGE)/$(CASE) $(CURDIR)/$(BUILD)/bin $(CURDIR)/$(BUILD)/golden-out/$(STAGE)/$(CASE)

$(STAGE_TARGETS): build
	$(MAKE) --no-print-directory -f pipeline/stages.mk BUILD=$(BUILD) CASE=$(CASE) RES=$(RES) NP=$(NP) $(STAGE_VARS) $@

clean:
	rm -rf $(BUILD)
