# The pulmo-thesis preset is reproducible: rerunning its calibration lands on the shipped
# preset's targets and parameters (a few minutes: label validation).
pulmo_add_script_test(NAME validation.circulation.calibration LABELS validation TIMEOUT 3600
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibration_reproducible.sh
          $<TARGET_FILE:pulmo-circulation> ${CMAKE_SOURCE_DIR}/data/circulation)
