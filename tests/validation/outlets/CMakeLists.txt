# Resistance outlets on the tree case (make validate; never part of make test): each
# outlet's flow against the network of the 3D branches plus R_k (tree_split.sh). Skipped (77)
# without the tree's demo mesh (make patient CASE=data/cases/tree RES=demo).
pulmo_add_script_test(NAME validation.outlets.tree_split
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tree_split.sh ${CMAKE_BINARY_DIR}
  LABELS validation TIMEOUT 3600)
set_tests_properties(validation.outlets.tree_split PROPERTIES SKIP_RETURN_CODE 77)
# Patient-a with Murray resistance outlets against its equal-pressure Full FSI run: valve
# events and peak inflow side by side (patient_resistance.sh; needs make patient first).
pulmo_add_script_test(NAME validation.outlets.patient_resistance.patient-a
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/patient_resistance.sh ${CMAKE_BINARY_DIR} patient-a
  LABELS validation TIMEOUT 3600)
set_tests_properties(validation.outlets.patient_resistance.patient-a PROPERTIES SKIP_RETURN_CODE 77)
# Resistance outlets on a 64-outlet tree made by pulmo-synth: the GMRES iterations against
# pressure outlets on the same flow history (many_outlets.sh, about 30 minutes).
pulmo_add_script_test(NAME validation.outlets.many_outlets
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/many_outlets.sh ${CMAKE_BINARY_DIR}
  LABELS validation TIMEOUT 7200)
set_tests_properties(validation.outlets.many_outlets PROPERTIES SKIP_RETURN_CODE 77)
