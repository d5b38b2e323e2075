# The report's page script (report/web): three.js and uPlot from npm, pinned
# by package-lock.json, bundled by esbuild into one script and one style
# sheet, which cli/ embeds in the natmo executable (natmo needs no node when
# it runs). `npm ci` runs at configure time, in the build tree
# (build/report_web/node_modules), again whenever the lock file changes;
# the bundle is built with natmo.
#
# Without node and npm, or when `npm ci` fails (no registry), natmo is built
# without the report, loudly: `natmo report` then says so and exits 1, and
# `natmo run --out` writes no report.html. -DNATMO_REQUIRE_REPORT=ON turns
# that into a configure error instead.
option(NATMO_BUILD_REPORT "Build the HTML report in (needs node and npm)" ON)
option(NATMO_REQUIRE_REPORT "Fail the configure when the report cannot be built" OFF)

set(NATMO_REPORT_ENABLED OFF)
set(NATMO_REPORT_WEB_DIR ${PROJECT_BINARY_DIR}/report_web)
set(NATMO_REPORT_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/web)

function(natmo_report_disabled why)
  if(NATMO_REQUIRE_REPORT)
    message(FATAL_ERROR "natmo: the report cannot be built: ${why}")
  endif()
  message(WARNING "natmo: building WITHOUT the HTML report: ${why}. "
                  "`natmo report` will say so and exit 1. Install Debian's "
                  "nodejs and npm (scripts/bootstrap.sh) and configure again.")
endfunction()

find_program(NATMO_NODE node)
find_program(NATMO_NPM npm)
if(NOT NATMO_BUILD_REPORT)
  message(STATUS "natmo: the HTML report is off (-DNATMO_BUILD_REPORT=OFF): "
                 "`natmo report` will say so and exit 1")
elseif(NOT NATMO_NODE OR NOT NATMO_NPM)
  natmo_report_disabled("node or npm not found")
else()
  # Copied: configure_file makes a changed package.json or lock file
  # re-run the configure (and npm ci).
  configure_file(${NATMO_REPORT_SOURCE_DIR}/package.json
                 ${NATMO_REPORT_WEB_DIR}/package.json COPYONLY)
  configure_file(${NATMO_REPORT_SOURCE_DIR}/package-lock.json
                 ${NATMO_REPORT_WEB_DIR}/package-lock.json COPYONLY)
  file(SHA256 ${NATMO_REPORT_SOURCE_DIR}/package-lock.json lock_hash)
  set(stamp ${NATMO_REPORT_WEB_DIR}/npm-ci.stamp)
  set(installed "")
  if(EXISTS ${stamp})
    file(READ ${stamp} installed)
  endif()
  set(esbuild ${NATMO_REPORT_WEB_DIR}/node_modules/esbuild/bin/esbuild)
  if(NOT installed STREQUAL lock_hash OR NOT EXISTS ${esbuild})
    message(STATUS "natmo: npm ci in ${NATMO_REPORT_WEB_DIR} (the report's libraries)")
    execute_process(
      COMMAND ${NATMO_NPM} ci --no-audit --no-fund --loglevel=error
      WORKING_DIRECTORY ${NATMO_REPORT_WEB_DIR}
      RESULT_VARIABLE npm_status
      OUTPUT_VARIABLE npm_output
      ERROR_VARIABLE npm_output)
    if(npm_status EQUAL 0 AND EXISTS ${esbuild})
      file(WRITE ${stamp} "${lock_hash}")
    else()
      file(REMOVE ${stamp})
      string(SUBSTRING "${npm_output}" 0 300 npm_start)
      natmo_report_disabled(
        "`npm ci` failed (${npm_status}) in ${NATMO_REPORT_WEB_DIR}: ${npm_start}")
    endif()
  endif()
  if(EXISTS ${stamp})
    set(NATMO_REPORT_ENABLED ON)
  endif()
endif()

if(NATMO_REPORT_ENABLED)
  file(GLOB NATMO_REPORT_WEB_SOURCES CONFIGURE_DEPENDS
       ${NATMO_REPORT_SOURCE_DIR}/src/*.js ${NATMO_REPORT_SOURCE_DIR}/src/*.css)
  set(NATMO_REPORT_BUNDLE ${NATMO_REPORT_WEB_DIR}/out/report.js
                          ${NATMO_REPORT_WEB_DIR}/out/report.css)
  # NODE_PATH: the sources stay in the source tree, the packages in the
  # build tree.
  add_custom_command(
    OUTPUT ${NATMO_REPORT_BUNDLE}
    COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${NATMO_REPORT_WEB_DIR}/node_modules
            ${esbuild} ${NATMO_REPORT_SOURCE_DIR}/src/main.js
            --bundle --minify --format=iife --target=es2020
            --legal-comments=none --log-level=warning
            --outfile=${NATMO_REPORT_WEB_DIR}/out/report.js
    DEPENDS ${NATMO_REPORT_WEB_SOURCES} ${stamp}
    COMMENT "Bundling the report's script (esbuild)"
    VERBATIM)
  # The target that builds it; natmo depends on it (an output of another
  # folder's custom command is not rebuilt otherwise).
  add_custom_target(natmo_report_bundle DEPENDS ${NATMO_REPORT_BUNDLE})
  message(STATUS "natmo: the HTML report is built in (${NATMO_NODE})")
else()
  set(NATMO_REPORT_BUNDLE "")
endif()
set(NATMO_REPORT_ENABLED ${NATMO_REPORT_ENABLED} PARENT_SCOPE)
set(NATMO_REPORT_BUNDLE "${NATMO_REPORT_BUNDLE}" PARENT_SCOPE)
set(NATMO_REPORT_WEB_DIR ${NATMO_REPORT_WEB_DIR} PARENT_SCOPE)
set(NATMO_NODE ${NATMO_NODE} PARENT_SCOPE)
