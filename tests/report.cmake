# The HTML report in a real browser (tests/report/browser_test.mjs): headless
# Chromium driven by puppeteer-core from report/web's pinned packages.
# Skipped, loudly (ctest lists it as skipped, not passed), when natmo was
# built without the report or there is no Chromium.
set(NATMO_CHROMIUM /usr/bin/chromium CACHE FILEPATH
    "The Chromium the report's browser test drives")
if(NATMO_REPORT_ENABLED)
  add_test(NAME test_report_browser
           COMMAND ${NATMO_NODE} ${CMAKE_CURRENT_LIST_DIR}/report/browser_test.mjs
                   --natmo $<TARGET_FILE:natmo>
                   --source ${PROJECT_SOURCE_DIR}
                   --modules ${NATMO_REPORT_WEB_DIR}
                   --chromium ${NATMO_CHROMIUM}
                   --out ${PROJECT_BINARY_DIR}/report_screenshots)
else()
  add_test(NAME test_report_browser
           COMMAND sh -c "echo 'SKIPPED: natmo was built without the HTML report (no node/npm, or npm ci failed): the report was not tested in a browser'; exit 77")
endif()
set_tests_properties(test_report_browser PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300)
