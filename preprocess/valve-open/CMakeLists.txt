# pulmo-valve-open (thesis 3.2.3). Links pulmo_valve, the library of preprocess/valve-place
# (same wing): build both areas together.
if(PULMO_AREAS AND NOT "valve-place" IN_LIST PULMO_AREAS)
  message(FATAL_ERROR "preprocess/valve-open links the library of preprocess/valve-place: add valve-place to PULMO_AREAS")
endif()
pulmo_add_stage(NAME pulmo-valve-open SOURCES main.cpp LIBS pulmo_valve)
