# tools/geode: the Geode LX build and the deterministic Geode time estimate.
#  - qmb_icount: QEMU TCG plugin (host .so) counting executed instructions
#  - geode_estimate.py + geode_cost.tsv: weights the counts, cycles and ms
#  - the Geode cross build (target/) as a sub-build of the host build, with
#    its unit tests as one host test (geode_unit_tests)
option(QMB_GEODE_BUILD "build the Geode (i586/x87) tree as part of the host build" ON)

add_library(qmb_icount MODULE qmb_icount.c)
target_compile_options(qmb_icount PRIVATE ${QMB_WARNINGS} -fvisibility=hidden)
set_target_properties(qmb_icount PROPERTIES PREFIX "lib" C_VISIBILITY_PRESET hidden)

find_program(QMB_QEMU_I386 qemu-i386)
find_program(QMB_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT QMB_PYTHON3)
  find_program(QMB_PYTHON3 python3)
endif()
set(QMB_GEODE_ESTIMATE ${CMAKE_CURRENT_SOURCE_DIR}/geode_estimate.py CACHE INTERNAL "")
set(QMB_GEODE_COST_TABLE ${CMAKE_CURRENT_SOURCE_DIR}/geode_cost.tsv CACHE INTERNAL "")

# does the host compiler make 32-bit programs?
if(QMB_GEODE_BUILD AND NOT DEFINED QMB_HAVE_M32)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/m32_probe.c "int main(void) { return 0; }\n")
  execute_process(COMMAND ${CMAKE_C_COMPILER} -m32 -static -no-pie
                          ${CMAKE_CURRENT_BINARY_DIR}/m32_probe.c -o ${CMAKE_CURRENT_BINARY_DIR}/m32_probe
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    set(QMB_HAVE_M32 ON CACHE INTERNAL "")
  else()
    set(QMB_HAVE_M32 OFF CACHE INTERNAL "")
  endif()
endif()

if(QMB_GEODE_BUILD AND QMB_QEMU_I386 AND QMB_HAVE_M32)
  include(ExternalProject)
  set(geode_dir ${CMAKE_BINARY_DIR}/geode)
  set(gen_args)
  set(gen_deps)
  if(QMB_GENERATED_MODEL_SOURCES_NAO AND QMB_GENERATED_MODEL_SOURCES_NAO_FULL)
    string(REPLACE ";" "|" gen_nao "${QMB_GENERATED_MODEL_SOURCES_NAO}")
    list(APPEND gen_args "-DQMB_GENERATED_MODEL_SOURCES_NAO=${gen_nao}"
                         "-DQMB_GENERATED_MODEL_SOURCES_NAO_FULL=${QMB_GENERATED_MODEL_SOURCES_NAO_FULL}")
    if(TARGET qmb_models_generated)
      list(APPEND gen_deps qmb_models_generated)
    endif()
  endif()
  ExternalProject_Add(qmb_geode
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/target
    BINARY_DIR ${geode_dir}
    LIST_SEPARATOR "|"
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/port/toolchain-geode.cmake
               -DCMAKE_BUILD_TYPE=RelWithDebInfo
               -DQMB_ASSERTS=OFF -DQMB_FLOAT=${QMB_FLOAT}
               ${gen_args}
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    DEPENDS ${gen_deps}
    USES_TERMINAL_BUILD ON)
  set(QMB_GEODE_BIN_DIR ${geode_dir} CACHE INTERNAL "the Geode sub-build")
  set(QMB_GEODE_RUN ${geode_dir}/qmb-bench-run CACHE INTERNAL "")
  set(QMB_GEODE_RUN_FULL ${geode_dir}/qmb-bench-run-full CACHE INTERNAL "")

  # the Geode tree's own tests (unit tests under QEMU, no-SSE check, replays)
  # (under the emulator the cases run ~10x slower: Check's timeouts scaled)
  add_test(NAME geode_unit_tests
    COMMAND ${CMAKE_COMMAND} -E env CK_TIMEOUT_MULTIPLIER=8
            ${CMAKE_CTEST_COMMAND} --test-dir ${geode_dir} --output-on-failure -j2)
  set_tests_properties(geode_unit_tests PROPERTIES LABELS "geode" TIMEOUT 900)
else()
  message(STATUS "qmb: no Geode sub-build (needs qemu-i386 and gcc -m32: gcc-multilib, "
                 "libc6-dev-i386, check:i386, libsubunit-dev:i386, qemu-user)")
  set(QMB_GEODE_BIN_DIR "" CACHE INTERNAL "")
  set(QMB_GEODE_RUN "" CACHE INTERNAL "")
  set(QMB_GEODE_RUN_FULL "" CACHE INTERNAL "")
endif()

# the counter and the cost table on a workload with known counts
if(QMB_GEODE_BIN_DIR)
  add_test(NAME geode_counter_selftest
    COMMAND ${QMB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_selftest.py
            ${QMB_GEODE_ESTIMATE} $<TARGET_FILE:qmb_icount> ${QMB_GEODE_BIN_DIR}/geode-selftest)
  set_tests_properties(geode_counter_selftest PROPERTIES LABELS "geode;budget")
endif()
