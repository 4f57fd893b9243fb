# Coverage of src/ by the unit suites (tests/fuzz/README.md, "Coverage"):
# coverage_unit builds the library and the unit suites with gcc --coverage
# in build/coverage, runs the unit suites and reports line and branch
# coverage of src/ with gcovr (build/coverage/coverage.txt, .json and html/).
if(QMB_SANITIZE OR CMAKE_CROSSCOMPILING)
  return()
endif()
find_program(QMB_GCOVR gcovr)
if(QMB_GCOVR)
  # the floors the test enforces (percent); raise them as the suites grow
  set(QMB_COVERAGE_MIN_LINE 99 CACHE STRING "coverage_unit fails below this line coverage of src/")
  set(QMB_COVERAGE_MIN_BRANCH 98 CACHE STRING "... and below this branch coverage")
  add_test(NAME coverage_unit
    COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS
            bash ${CMAKE_CURRENT_SOURCE_DIR}/coverage.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/coverage ${QMB_GCOVR} ${QMB_COVERAGE_MIN_LINE}
                 ${QMB_COVERAGE_MIN_BRANCH})
  set_tests_properties(coverage_unit PROPERTIES LABELS coverage TIMEOUT 900)
else()
  qmb_unavailable_test(coverage_unit coverage "coverage_unit needs gcovr (Debian package gcovr)")
endif()
