# The stage graph: one file target per stage output, so that changing one stage's
# parameter file (or input) reruns that stage and those after it, and nothing before.
#
#   make -f pipeline/stages.mk patient CASE=data/cases/patient-a RES=demo NP=2
#   make -f pipeline/stages.mk surface CASE=...        (one stage and what it needs)
#
# A case folder holds the input surface (artery-open.stl, or SURFACE=... in case.mk),
# landmarks.json and, optionally, parameter files. Each stage's parameter file is the first
# that exists of: CASE/<stage>.<RES>.prm, CASE/<stage>.prm, data/defaults/<stage>.<RES>.prm,
# data/defaults/<stage>.prm. CASE/case.mk may set the variables below (SURFACE,
# SURFACE_UNIT, CIRC_PRESET, TEMPLATE). Outputs go to runs/<case>/<RES>/.

TOP := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST))/..)))
BUILD ?= $(TOP)/build
BIN := $(abspath $(BUILD))/bin
CASE ?= $(TOP)/data/cases/patient-a
RES ?= demo
NP ?= 2
CASE_DIR := $(abspath $(CASE))
CASE_NAME := $(notdir $(CASE_DIR))
RUNS ?= $(TOP)/runs
RUN := $(RUNS)/$(CASE_NAME)/$(RES)

SURFACE := $(CASE_DIR)/artery-open.stl
SURFACE_UNIT := mm
LANDMARKS := $(CASE_DIR)/landmarks.json
CIRC_PRESET := pulmo-thesis
TEMPLATE := $(TOP)/data/valve/template.vtp
-include $(CASE_DIR)/case.mk

MPIRUN := OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe -np $(NP)
XVFB := $(shell command -v xvfb-run >/dev/null && [ -z "$$DISPLAY" ] && echo xvfb-run -a)

# prm_of(stage): the parameter file used for a stage (empty if none).
prm_of = $(firstword $(wildcard $(CASE_DIR)/$(1).$(RES).prm $(CASE_DIR)/$(1).prm \
           $(TOP)/data/defaults/$(1).$(RES).prm $(TOP)/data/defaults/$(1).prm))
prm_flag = $(if $(call prm_of,$(1)),--prm $(call prm_of,$(1)))
say = @echo "== [$(CASE_NAME)/$(RES)] $(1)"

.PHONY: patient circulation surface tetmesh tet2hex valve-place valve-open fsi post
patient: $(RUN)/post/report.html
	@echo "== [$(CASE_NAME)/$(RES)] done: report in $(RUN)/post/report.html"
circulation: $(RUN)/circulation/bc.csv
surface: $(RUN)/surface.vtp
tetmesh: $(RUN)/tet.vtu
tet2hex: $(RUN)/hex.vtu
valve-place: $(RUN)/valve-closed.vtp
valve-open: $(RUN)/valve.vtp
fsi: $(RUN)/fsi/summary.json
post: $(RUN)/post/report.html

$(RUN):
	@mkdir -p $@

$(RUN)/circulation/bc.csv: $(call prm_of,circulation) | $(RUN)
	$(call say,circulation: 0D closed loop -> boundary pressures)
	$(BIN)/pulmo-circulation --preset $(CIRC_PRESET) $(call prm_flag,circulation) -o $(RUN)/circulation

# The valve region (finest mesh) is the ring plane of the landmarks, converted to metres.
VALVE_POINT = $(shell python3 -c "import json;d=json.load(open('$(LANDMARKS)'));s={'mm':1e-3,'cm':1e-2,'m':1}[d['unit']];print(','.join(str(s*v) for v in d['ring_plane']['point']))")

$(RUN)/surface.vtp: $(SURFACE) $(LANDMARKS) $(call prm_of,surface) | $(RUN)
	$(call say,surface: repair + cap + tag + remesh)
	$(BIN)/pulmo-surface -i $(SURFACE) --length-unit $(SURFACE_UNIT) $(call prm_flag,surface) \
	  --set remesh/valve_point=$(VALVE_POINT) -o $@

$(RUN)/tet.vtu: $(RUN)/surface.vtp $(call prm_of,tetmesh)
	$(call say,tetmesh: TetGen tetrahedra)
	$(BIN)/pulmo-tetmesh -i $< $(call prm_flag,tetmesh) -o $@

$(RUN)/hex.vtu: $(RUN)/tet.vtu $(call prm_of,tet2hex)
	$(call say,tet2hex: four hexahedra per tetrahedron)
	$(BIN)/pulmo-tet2hex -i $< $(call prm_flag,tet2hex) -o $@

$(RUN)/valve-closed.vtp: $(TEMPLATE) $(LANDMARKS) $(RUN)/surface.vtp $(call prm_of,valve-place)
	$(call say,valve-place: ICP registration + rotation + resizing)
	$(BIN)/pulmo-valve-place --template $(TEMPLATE) --artery $(RUN)/surface.vtp \
	  --landmarks $(LANDMARKS) $(call prm_flag,valve-place) -o $@

$(RUN)/valve.vtp: $(RUN)/valve-closed.vtp $(TEMPLATE) $(RUN)/surface.vtp $(call prm_of,valve-open)
	$(call say,valve-open: open configuration and opening field)
	$(BIN)/pulmo-valve-open --valve $< --template $(TEMPLATE) --artery $(RUN)/surface.vtp \
	  $(call prm_flag,valve-open) -o $@

$(RUN)/fsi/summary.json: $(RUN)/hex.vtu $(RUN)/valve.vtp $(RUN)/circulation/bc.csv $(call prm_of,fsi)
	$(call say,fsi: 3D-0D fluid-valve solver on $(NP) ranks)
	$(MPIRUN) $(BIN)/pulmo-fsi --mesh $(RUN)/hex.vtu --valve $(RUN)/valve.vtp \
	  --bc $(RUN)/circulation/bc.csv $(call prm_flag,fsi) -o $(RUN)/fsi

$(RUN)/post/report.html: $(RUN)/fsi/summary.json $(RUN)/hex.vtu $(call prm_of,post)
	$(call say,post: WSS + Q-criterion + pressure jumps + images + report)
	$(XVFB) $(BIN)/pulmo-post --run $(RUN)/fsi --mesh $(RUN)/hex.vtu $(call prm_flag,post) -o $(RUN)/post
