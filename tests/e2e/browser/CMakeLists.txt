# pulmo-post's report.html as a person opens it (tests/e2e/README.md): headless Chromium at
# 1366x768 checks that every image loads and that there is no horizontal scroll, and keeps
# screenshots in ${CMAKE_BINARY_DIR}/e2e-out/browser. Reads the report e2e.tiny writes (the
# e2e_tiny_run fixture, so e2e.tiny runs first); skipped (77) where Chromium is missing.
pulmo_add_script_test(NAME e2e.report_browser
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_report.py
          ${CMAKE_BINARY_DIR}/e2e-out/tiny/runs/tiny/demo/post/report.html
          ${CMAKE_BINARY_DIR}/e2e-out/browser
  LABELS "e2e" TIMEOUT 180 SKIP_RETURN_CODE 77)
set_tests_properties(e2e.report_browser PROPERTIES FIXTURES_REQUIRED e2e_tiny_run)
