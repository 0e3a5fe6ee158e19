# pulmo-landmarks on the seven patients of issue 20 (patient-a, patient-b and five variants of
# patient-a made here by pulmo-synth), then pulmo-valve-place and pulmo-valve-open on the
# landmarks it finds: the table of README.md "Validation". Label validation (make validate).
if(TARGET pulmo-synth AND TARGET pulmo-surface AND TARGET pulmo-valve-place AND TARGET pulmo-valve-open)
  pulmo_add_script_test(NAME validation.landmarks.seven_patients
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/seven_patients.py ${CMAKE_SOURCE_DIR}
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/validation-out/landmarks
    LABELS validation TIMEOUT 1200)
else()
  message(STATUS "validation.landmarks.seven_patients needs the synth, surface, valve-place and valve-open areas: not built")
endif()
