# The Geode cross build: the whole qmb tree (library and unit tests) plus
# the static replay programs of the benchmark and the no-SSE check.
#
#   cmake -S tools/geode/target -B build-geode \
#         -DCMAKE_TOOLCHAIN_FILE=port/toolchain-geode.cmake
#   cmake --build build-geode && ctest --test-dir build-geode
#
# (cmake -S . with the same toolchain file builds the library and unit tests
# alone.) The host build makes this tree itself (tools/geode/CMakeLists.txt).
cmake_minimum_required(VERSION 3.16)
project(qmb_geode C)
get_filename_component(QMB_ROOT "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
enable_testing()

set(QMB_BUILD_TOOLS OFF CACHE BOOL "host tools are not built for the Geode" FORCE)
add_subdirectory(${QMB_ROOT} qmb)

# the benchmark's replay programs, static and non-PIE
include(${QMB_ROOT}/tools/bench/bench_targets.cmake)
qmb_bench_add_runners(STATIC)
# the replay regression's step program (tests/regress), static and non-PIE
include(${QMB_ROOT}/tests/regress/regress_step.cmake)
qmb_regress_add_step(STATIC)

# no SSE instruction in the library (objdump); the unit tests run under
# qemu-i386 -cpu pentium2, which traps any SSE instruction executed
find_program(QMB_OBJDUMP objdump REQUIRED)
add_test(NAME geode_no_sse
  COMMAND ${CMAKE_COMMAND} -DOBJDUMP=${QMB_OBJDUMP}
          "-DFILES=$<TARGET_FILE:qmb>;$<TARGET_FILE:qmb_full>;$<TARGET_FILE:qmb_port>"
          -P ${CMAKE_CURRENT_LIST_DIR}/check_no_sse.cmake)
set_tests_properties(geode_no_sse PROPERTIES LABELS "geode;memory")
# a replay of the default model in 32-bit under QEMU (smoke test)
add_test(NAME geode_replay_nao COMMAND qmb-bench-run nao --synthetic 0.2 --no-timing)
add_test(NAME geode_replay_nao_full COMMAND qmb-bench-run-full nao_full --synthetic 0.2 --no-timing)
set_tests_properties(geode_replay_nao geode_replay_nao_full PROPERTIES LABELS geode)

# a workload with known counts for the instruction counter's self-test
add_executable(geode-selftest ${CMAKE_CURRENT_LIST_DIR}/geode_selftest.c)
target_link_options(geode-selftest PRIVATE -static -no-pie)
