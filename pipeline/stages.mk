# The stage graph: one file target per stage output, so that changing one stage's
# parameter file (or input) reruns that stage and those after it, and nothing before.
#
#   make -f pipeline/stages.mk patient CASE=data/cases/patient-a RES=demo NP=2
#   make -f pipeline/stages.mk surface CASE=...        (one stage and what it needs)
#   make -f pipeline/stages.mk trial|cycle|sweep|calibrate CASE=... RES=...
#
# A case folder holds the input surface (artery-open.stl, or its only .stl/.vtp, or
# SURFACE=... in case.mk), optionally landmarks.json (else pulmo-landmarks finds them) and
# parameter files. A stage reads the defaults' parameter file
# (data/defaults/<stage>.<RES>.prm, else data/defaults/<stage>.prm), then the case's own
# (CASE/<stage>.<RES>.prm, else CASE/<stage>.prm), which overrides only what it sets (the
# calibrated valve of data/cases/patient-*/fsi.<RES>.prm). CASE/case.mk may set the variables below (SURFACE,
# SURFACE_UNIT, CIRC_PRESET, TEMPLATE, FSI_PRESSURE, OUTLETS, OUTLET_SPLIT, FSI_FLAGS). Outputs go to
# runs/<case>/<RES>/.
# VALVE=full-fsi|instantaneous|... overrides the fsi parameter file's valve/motion.

TOP := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST))/..)))
BUILD ?= $(TOP)/build
BIN := $(abspath $(BUILD))/bin
CASE ?= $(TOP)/data/cases/patient-a
RES ?= demo
NP ?= 2
VALVE ?=
CASE_DIR := $(abspath $(CASE))
CASE_NAME := $(notdir $(CASE_DIR))
RUNS ?= $(TOP)/runs
RUN := $(abspath $(RUNS))/$(CASE_NAME)/$(RES)

# The input surface: artery-open.stl, else the case folder's only .stl or .vtp.
SURFACE := $(firstword $(wildcard $(CASE_DIR)/artery-open.stl) \
             $(if $(word 2,$(wildcard $(CASE_DIR)/*.stl $(CASE_DIR)/*.vtp)),,$(wildcard $(CASE_DIR)/*.stl $(CASE_DIR)/*.vtp)))
# Empty: the file's LengthUnit, else the unit pulmo-surface infers from the open ends (it
# says which, and why).
SURFACE_UNIT :=
# The case's landmarks.json wins; without one, pulmo-landmarks finds them (below).
LANDMARKS = $(or $(wildcard $(CASE_DIR)/landmarks.json),$(AUTO_LANDMARKS))
AUTO_LANDMARKS = $(RUN)/landmarks.json
CIRC_PRESET := pulmo-thesis
TEMPLATE := $(TOP)/data/valve/template.vtp
# Pressure boundaries of the 3D run: empty means "inlet (tag 2): p_in, every outlet: p_out",
# read from the surface stage's quality.json; a case.mk may give its own mapping.
FSI_PRESSURE :=
# The outlets' model: pressure (every outlet at p_AR,PUL, the thesis), resistance or rcr
# (Windkessel), both at p_d = p_VEN,PUL with R_AR,PUL split over the outlets by OUTLET_SPLIT
# (murray: R_k ~ A_k^(-3/2), or a JSON file of flow shares); pipeline/outlet_models.py.
OUTLETS := pressure
OUTLET_SPLIT := murray
# The 3D-0D coupling: one-way (bc.csv's pressures, the thesis) or two-way (the 0D model of
# circulation/ advanced with the 3D flows; solver/fsi/README.md 'Two-way coupling'). A
# two-way run writes fsi-two-way/ and post-two-way/ beside the one-way fsi/ and post/.
COUPLING := one-way
-include $(CASE_DIR)/case.mk

# A run keeps going on a half-written output of a failed stage never: delete it.
.DELETE_ON_ERROR:

MPIRUN := OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np $(NP)
XVFB := $(shell command -v xvfb-run >/dev/null && [ -z "$$DISPLAY" ] && echo xvfb-run -a)

# prm_of(stage): the parameter files a stage reads, defaults first, then the case's (either
# may be absent); prm_flag(stage): them as --prm options, in that order.
prm_of = $(firstword $(wildcard $(TOP)/data/defaults/$(1).$(RES).prm $(TOP)/data/defaults/$(1).prm)) \
         $(firstword $(wildcard $(CASE_DIR)/$(1).$(RES).prm $(CASE_DIR)/$(1).prm))
prm_flag = $(foreach f,$(call prm_of,$(1)),--prm $(f))
# print-prm STAGE=fsi: those files, for scripts that run a stage outside the graph (the
# Full FSI validation, the fsi-valve bench), so that the lookup lives here only.
print-prm:
	@echo $(call prm_of,$(STAGE))
# say(text): a progress line with the wall-clock time, so each stage's duration shows.
say = @echo "== [$(CASE_NAME)/$(RES) $$(date +%H:%M:%S)] $(1)"

.PHONY: patient circulation landmarks surface tetmesh tet2hex valve-place valve-open fsi post \
        trial cycle sweep calibrate calibrate-valve print-prm
COUPLED := $(if $(filter two-way,$(COUPLING)),-two-way)
patient: $(RUN)/post$(COUPLED)/report.html
	@echo "== [$(CASE_NAME)/$(RES)] done: report in $(RUN)/post$(COUPLED)/report.html"
circulation: $(RUN)/circulation/bc.csv
landmarks: $(LANDMARKS)
surface: $(RUN)/surface.vtp
tetmesh: $(RUN)/tet.vtu
tet2hex: $(RUN)/hex.vtu
valve-place: $(RUN)/valve-closed.vtp
valve-open: $(RUN)/valve.vtp
fsi: $(RUN)/fsi$(COUPLED)/summary.json
post: $(RUN)/post$(COUPLED)/report.html

$(RUN):
	@mkdir -p $@

$(RUN)/circulation/bc.csv: $(call prm_of,circulation) | $(RUN)
	$(call say,circulation: 0D closed loop -> boundary pressures (thesis 2.6; 4.2))
	$(BIN)/pulmo-circulation --preset $(CIRC_PRESET) $(call prm_flag,circulation) -o $(RUN)/circulation

# The valve region (finest mesh) is the ring plane of the landmarks, converted to metres.
# A broken landmarks file is left to pulmo-valve-place to diagnose: these print nothing.
LANDMARK_PY = python3 -c "import json,sys;d=json.load(open(sys.argv[1]));s={'mm':1e-3,'cm':1e-2,'m':1}[d['unit']];r=d['ring_plane'];print(sys.argv[2]+'='+','.join(str(s*v if sys.argv[2]=='point' else v) for v in r[sys.argv[2]]))" $(LANDMARKS)
valve_plane_flags = $$($(LANDMARK_PY) point 2>/dev/null | sed 's/^point=/--set remesh\/valve_point=/') \
                    $$($(LANDMARK_PY) normal 2>/dev/null | sed 's/^normal=/--set remesh\/valve_normal=/')

unit_flag = $(if $(SURFACE_UNIT),--length-unit $(SURFACE_UNIT))
check_surface = @[ -n "$(SURFACE)" ] || { echo "pulmo: case folder '$(CASE_DIR)' has no artery-open.stl and not exactly one .stl or .vtp: set SURFACE in its case.mk" >&2; exit 1; }

$(RUN)/surface.vtp: $(SURFACE) $(call prm_of,surface) | $(RUN) $(LANDMARKS)
	$(check_surface)
	$(call say,surface: repair + cap + tag + remesh (thesis 3.1))
	$(BIN)/pulmo-surface -i $(SURFACE) $(unit_flag) $(call prm_flag,surface) \
	  $(valve_plane_flags) -o $@

# Landmarks for a case that brings none: the surface capped and tagged with the case's
# surface parameters at the input's own edge length (no preset: the valve plane is not
# known yet), then pulmo-landmarks on it.
$(RUN)/landmarks-capped.vtp: $(SURFACE) $(call prm_of,surface) | $(RUN)
	$(check_surface)
	$(call say,landmarks: the case has no landmarks.json: capping for pulmo-landmarks)
	$(BIN)/pulmo-surface -i $(SURFACE) $(unit_flag) $(call prm_flag,surface) \
	  --set remesh/preset=none --set remesh/sizing=constant --set remesh/edge_length=0 -o $@
$(AUTO_LANDMARKS): $(RUN)/landmarks-capped.vtp $(call prm_of,landmarks)
	$(call say,landmarks: ring plane + stent vertices + commissures found on the artery (pulmo-landmarks))
	$(BIN)/pulmo-landmarks -i $< $(call prm_flag,landmarks) -o $@

$(RUN)/tet.vtu: $(RUN)/surface.vtp $(call prm_of,tetmesh)
	$(call say,tetmesh: TetGen tetrahedra (thesis 3.1))
	$(BIN)/pulmo-tetmesh -i $< $(call prm_flag,tetmesh) -o $@

$(RUN)/hex.vtu: $(RUN)/tet.vtu $(call prm_of,tet2hex)
	$(call say,tet2hex: four hexahedra per tetrahedron (thesis 3.1))
	$(BIN)/pulmo-tet2hex -i $< $(call prm_flag,tet2hex) -o $@

$(RUN)/valve-closed.vtp: $(TEMPLATE) $(LANDMARKS) $(RUN)/surface.vtp $(call prm_of,valve-place)
	$(call say,valve-place: ICP registration + rotation + resizing (thesis 3.2.2))
	$(BIN)/pulmo-valve-place --template $(TEMPLATE) --artery $(RUN)/surface.vtp \
	  --landmarks $(LANDMARKS) $(call prm_flag,valve-place) -o $@

$(RUN)/valve.vtp: $(RUN)/valve-closed.vtp $(TEMPLATE) $(RUN)/surface.vtp $(call prm_of,valve-open)
	$(call say,valve-open: open configuration and opening field (thesis 3.2.3))
	$(BIN)/pulmo-valve-open --valve $< --template $(TEMPLATE) --artery $(RUN)/surface.vtp \
	  $(call prm_flag,valve-open) -o $@

# pressure_map: "inlet: p_in; outlet_1: p_out; ..." from the caps of the surface stage
# (p_ven for modelled outlets); outlet_flags: their resistances or RCR values, from the cap
# areas and the circulation's R_AR,PUL and C_AR,PUL.
OUTLETS_PY = python3 $(TOP)/pipeline/outlet_models.py
pressure_map = $(if $(FSI_PRESSURE),$(FSI_PRESSURE),$$($(OUTLETS_PY) pressure $(RUN)/surface.quality.json --outlets $(OUTLETS) \
  --coupling $(COUPLING)))
coupling_flags = $(if $(COUPLED),--set circulation/coupling=two-way \
  --set "circulation/parameter file=$(RUN)/circulation/circulation.used.prm")
outlet_flags = $(if $(filter resistance rcr,$(OUTLETS)),--set "boundary conditions/$(OUTLETS)=$$($(OUTLETS_PY) $(OUTLETS) \
  $(RUN)/surface.quality.json $(1) --split $(OUTLET_SPLIT))")

# fsi_run(name, prm stage, folder): pulmo-fsi with the parameter file of <prm stage>, then
# FSI_FLAGS (more pulmo-fsi options for every run of the case, e.g. --set time/adaptive=true).
define fsi_run
$(3)/summary.json: $(RUN)/hex.vtu $(RUN)/valve.vtp $(RUN)/circulation/bc.csv $(call prm_of,$(2))
	$$(call say,$(1): 3D-0D fluid-valve solver on $(NP) ranks (thesis 2.5; 4.3-4.5))
	rm -rf $(3)
	$(MPIRUN) $(BIN)/pulmo-fsi --mesh $(RUN)/hex.vtu --valve $(RUN)/valve.vtp \
	  --bc $(RUN)/circulation/bc.csv $(call prm_flag,$(2)) \
	  --set "boundary conditions/pressure=$$(pressure_map)" $$(call outlet_flags,$(RUN)/circulation/summary.json) \
	  $$(coupling_flags) $(if $(filter fsi,$(1)),$(if $(VALVE),--set valve/motion=$(VALVE))) $(FSI_FLAGS) -o $(3)
endef

# post_run(name, fsi folder, post folder)
define post_run
$(3)/report.html: $(2)/summary.json $(RUN)/hex.vtu $(call prm_of,post)
	$$(call say,$(1): WSS + Q-criterion + pressure jumps + images + report (thesis 4.3-4.5))
	$(XVFB) $(BIN)/pulmo-post --run $(2) --mesh $(RUN)/hex.vtu --circulation $(RUN)/circulation/circulation.csv \
	  $(call prm_flag,post) \
	  --set "report/case=$(CASE_NAME) ($(RES))" -o $(3)
endef

$(eval $(call fsi_run,fsi,fsi,$(RUN)/fsi$(COUPLED)))
$(eval $(call post_run,post,$(RUN)/fsi$(COUPLED),$(RUN)/post$(COUPLED)))

# Scenario Trial (thesis 4.3): prescribed instantaneous opening/closing (Table 4.2).
$(eval $(call fsi_run,trial,fsi-trial,$(RUN)/trial))
$(eval $(call post_run,trial post,$(RUN)/trial,$(RUN)/trial-post))
trial: $(RUN)/trial-post/report.html
	@echo "== [$(CASE_NAME)/$(RES)] trial done: report in $(RUN)/trial-post/report.html"

# A full beat, for the cycle-averaged wall indices (TAWSS, OSI, RRT over T = 0.8 s).
$(eval $(call fsi_run,cycle,fsi-cycle,$(RUN)/cycle))
$(eval $(call post_run,cycle post,$(RUN)/cycle,$(RUN)/cycle-post))
cycle: $(RUN)/cycle-post/report.html
	@echo "== [$(CASE_NAME)/$(RES)] cycle done: report in $(RUN)/cycle-post/report.html"

# Table 4.1 (thesis 4.2): the pulmonary valve's diode resistances, 0D model, one parameter
# at a time around the defaults Rmin = 0.0075, Rmax = 75006.2 mmHg s/mL.
SWEEP_RMIN := 0,0.0001,0.0005,0.001,0.002,0.004,0.006,0.0075,0.008,0.1
SWEEP_RMAX := 1000,3000,4000,5000,10000,75006.2,80000,100000,500000
# SWEEP3D=1 adds the 3D on-off runs of figures 4.4 and 4.7 (hours at thesis resolution).
SWEEP3D ?=
SWEEP3D_RMIN := 0.004,0.006,0.0075,0.008,0.1
SWEEP3D_RMAX := 5000,10000,75006.2,100000
SWEEP := $(abspath $(RUNS))/sweep
sweep: $(SWEEP)/Rmin/sweep.json $(SWEEP)/Rmax/sweep.json $(if $(SWEEP3D),sweep3d)
	@echo "== [sweep] done: $(SWEEP)/Rmin and $(SWEEP)/Rmax (0D)$(if $(SWEEP3D), and $(RUN)/sweep3d (3D))"
$(SWEEP)/%/sweep.json: $(call prm_of,circulation)
	$(call say,sweep: 0D $* of the pulmonary valve (thesis Table 4.1))
	$(BIN)/pulmo-circulation --preset $(CIRC_PRESET) $(call prm_flag,circulation) \
	  --sweep valves/pulmonary/$*=$(if $(filter Rmin,$*),$(SWEEP_RMIN),$(SWEEP_RMAX)) -o $(SWEEP)/$*

.PHONY: sweep3d
sweep3d: $(RUN)/hex.vtu $(RUN)/valve.vtp
	@set -e; for kv in $(foreach v,$(subst $(comma), ,$(SWEEP3D_RMIN)),Rmin=$(v)) \
	                   $(foreach v,$(subst $(comma), ,$(SWEEP3D_RMAX)),Rmax=$(v)); do \
	  out=$(RUN)/sweep3d/$$kv; [ -f $$out/fsi/summary.json ] && continue; \
	  echo "== [$(CASE_NAME)/$(RES) $$(date +%H:%M:%S)] sweep3d: $$kv (0D, then 3D on-off)"; \
	  $(BIN)/pulmo-circulation --preset $(CIRC_PRESET) $(call prm_flag,circulation) \
	    --set valves/pulmonary/$$kv -o $$out/circulation; \
	  $(MPIRUN) $(BIN)/pulmo-fsi --mesh $(RUN)/hex.vtu --valve $(RUN)/valve.vtp \
	    --bc $$out/circulation/bc.csv $(call prm_flag,fsi-trial) \
	    --set "boundary conditions/pressure=$(pressure_map)" $(call outlet_flags,$$out/circulation/summary.json) \
	    --set valve/on-off=true \
	    --set "valve/opening time=$$($(INVERSION_PY) $$out/circulation/summary.json opening_s)" \
	    --set "valve/closing time=$$($(INVERSION_PY) $$out/circulation/summary.json closing_s)" \
	    -o $$out/fsi; \
	done
comma := ,
# The on-off valve of the sweep opens and closes at that run's 0D pressure inversions.
INVERSION_PY = python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['inversions'][sys.argv[2]])"

# Calibration: the 0D pulmo-thesis preset fitted to its targets (thesis 4.2); the valve
# ODE's parameters are calibrate-valve's, below.
calibrate: $(abspath $(RUNS))/calibrate/calibration.json
	@echo "== [calibrate] done: $(abspath $(RUNS))/calibrate/ (pulmo-thesis.prm, calibration.json)"
$(abspath $(RUNS))/calibrate/calibration.json: $(TOP)/data/circulation/pulmo-thesis.targets.json
	$(call say,calibrate: 0D parameters against the pulmo-thesis targets)
	$(BIN)/pulmo-circulation --preset regazzoni2020 --calibrate $< -o $(dir $@)

# Full FSI valve calibration (thesis 4.4; solver/fsi/valve/calibrate/README.md): a
# proxy search, then resumable 3D runs in RUN/calibrate-valve (each evaluation a folder,
# reused when its summary.json exists). The second patient keeps beta, s, eta of the first:
#   make calibrate-valve CASE=data/cases/patient-a CALIBRATE_FLAGS="--from runs/patient-b/demo/calibrate-valve/calibration.json"
CALIBRATE_FLAGS ?=
calibrate-valve: $(RUN)/hex.vtu $(RUN)/valve.vtp $(RUN)/circulation/bc.csv
	$(call say,calibrate-valve: beta, gamma, s, eta of the Full FSI valve (thesis 4.4))
	python3 $(TOP)/solver/fsi/valve/calibrate/calibrate_valve.py --run $(RUN) --bin $(BIN) \
	  $(call prm_flag,fsi) --pressure "$(pressure_map)" --np $(NP) \
	  --out $(RUN)/calibrate-valve $(CALIBRATE_FLAGS)
