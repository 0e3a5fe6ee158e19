# pulmo-landmarks (issue 20). unit.landmarks: the library on analytic tubes (sections, the
# no-sinus rule, three sinus lobes, the three refusals) and the stage from the shell (outputs,
# one-sentence errors, exit 1). unit.landmarks.patients: synthetic patients made at test time
# by pulmo-synth and capped by pulmo-surface (skipped when those stages are not built),
# against their truth.json; one ctest entry per patient so that each stays well under 30 s.
pulmo_add_test(NAME unit.landmarks
  SOURCES test_geometry.cpp test_stage.cpp test_patients.cpp tubes.cpp
  LIBS pulmo_landmarks LABELS unit TIMEOUT 120
  ARGS --gtest_filter=-Patients*)
add_dependencies(unit.landmarks pulmo-landmarks)
foreach(stage pulmo-synth pulmo-surface)
  if(TARGET ${stage})
    add_dependencies(unit.landmarks ${stage})
  endif()
endforeach()
foreach(patient patient_a patient_b no_sinuses)
  add_test(NAME unit.landmarks.patients.${patient}
    COMMAND unit.landmarks --gtest_filter=Patients*${patient}*)
  set_tests_properties(unit.landmarks.patients.${patient} PROPERTIES LABELS unit TIMEOUT 120
    ENVIRONMENT "${PULMO_TEST_ENV}")
endforeach()
