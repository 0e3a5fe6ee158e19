# Regenerates version.cpp on every build, touching it only when the commit changed.
execute_process(COMMAND git -C ${SOURCE_DIR} describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE PULMO_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR PULMO_GIT_COMMIT STREQUAL "")
  set(PULMO_GIT_COMMIT unknown)
endif()
configure_file(${SOURCE_DIR}/pipeline/version.cpp.in ${OUTPUT} @ONLY)
