# Sanitizers (tests/fuzz/README.md, "Sanitizers"):
#  - sanitize_suite: the whole tree (library, tools, tests) built in
#    build/asan with -DQMB_SANITIZE=ON (ASan + UBSan, -fno-sanitize-recover,
#    leak check on) running the unit, cli, integration and fuzz_corpus tests;
#  - valgrind_tools: qmb-sim (1 s), qmb-estimator on its log and qmb-eval
#    under valgrind's memcheck.
if(QMB_SANITIZE OR CMAKE_CROSSCOMPILING)
  return() # no sub-build inside the sub-build
endif()

set(asan_dir ${CMAKE_BINARY_DIR}/asan)
add_test(NAME sanitize_suite
  COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS
          bash ${CMAKE_CURRENT_SOURCE_DIR}/sanitize_suite.sh ${PROJECT_SOURCE_DIR} ${asan_dir})
set_tests_properties(sanitize_suite PROPERTIES LABELS sanitize TIMEOUT 1800)

find_program(QMB_VALGRIND valgrind)
if(QMB_VALGRIND AND TARGET qmb-sim AND TARGET qmb-estimator AND TARGET qmb-eval)
  add_test(NAME valgrind_tools
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/valgrind_tools.sh ${QMB_VALGRIND}
            $<TARGET_FILE:qmb-sim> $<TARGET_FILE:qmb-estimator> $<TARGET_FILE:qmb-eval>
            ${CMAKE_CURRENT_BINARY_DIR}/valgrind)
  set_tests_properties(valgrind_tools PROPERTIES LABELS sanitize TIMEOUT 600)
else()
  qmb_unavailable_test(valgrind_tools sanitize
    "valgrind_tools needs valgrind (Debian package valgrind) and the tools")
endif()
