# Tests: Check unit suites (one per library module), then the tool tests.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)

# a test that cannot run on this machine: a warning why, and the test name
# (label label) that fails, so that the suite shows what is missing
function(qmb_unavailable_test name label why)
  message(WARNING "qmb: ${why}")
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E false)
  set_tests_properties(${name} PROPERTIES LABELS ${label})
endfunction()

add_subdirectory(unit)
if(QMB_BUILD_TOOLS)
  foreach(t install sim gen hil replay regress robots budget fuzz sanitize coverage mutation style)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}/CMakeLists.txt)
      add_subdirectory(${t})
    endif()
  endforeach()
endif()

# the same unit suites with qmb_real = float and the debug assertions on
# (a separate build tree)
if(NOT QMB_FLOAT AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME unit_float
    COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS bash -c
      "set -e; cmake -S '${PROJECT_SOURCE_DIR}' -B '${CMAKE_BINARY_DIR}/float' -DQMB_FLOAT=ON -DQMB_ASSERTS=ON -DQMB_BUILD_TOOLS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null; cmake --build '${CMAKE_BINARY_DIR}/float' -j 2 >/dev/null; ctest --test-dir '${CMAKE_BINARY_DIR}/float' -L unit --output-on-failure")
  set_tests_properties(unit_float PROPERTIES LABELS "unit;float" TIMEOUT 600)
endif()
