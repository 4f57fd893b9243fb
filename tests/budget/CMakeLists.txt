# tests/budget: the step, memory and stack budgets (README, "Budgets on the Geode") as ctest assertions.
#   label budget  - Geode LX estimate of the worst step of the default NAO
#                   model over the recorded walk <= 5 ms (deterministic:
#                   instruction counts under QEMU x cost table)
#   label timing  - host wall-clock per step, generous margins, best of
#                   several repetitions
#   label memory  - no heap symbol in the library; sizeof(qmb_data) and the
#                   deepest stack use of qmb_step (Geode build) under limits
# Limits (cache variables, so a board or a CI runner can tune them):
set(QMB_BUDGET_GEODE_WORST_MS 5.0 CACHE STRING "nao: Geode estimate, worst step (ms)")
set(QMB_BUDGET_HOST_MEDIAN_NS 250000 CACHE STRING "nao: host median ns per step")
set(QMB_BUDGET_DATA_BYTES 65536 CACHE STRING "nao: sizeof(qmb_data), 32-bit build")
set(QMB_BUDGET_STACK_BYTES 8192 CACHE STRING "every model: deepest stack of qmb_step")

find_program(QMB_NM nm REQUIRED)
set(libs $<TARGET_FILE:qmb> $<TARGET_FILE:qmb_full> $<TARGET_FILE:qmb_port>)
if(QMB_GEODE_BIN_DIR)
  list(APPEND libs ${QMB_GEODE_BIN_DIR}/qmb/src/libqmb.a ${QMB_GEODE_BIN_DIR}/qmb/src/libqmb_full.a
                   ${QMB_GEODE_BIN_DIR}/qmb/port/libqmb_port.a)
endif()
add_test(NAME memory_no_heap
  COMMAND ${CMAKE_COMMAND} -DNM=${QMB_NM} "-DFILES=${libs}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_no_heap.cmake)
set_tests_properties(memory_no_heap PROPERTIES LABELS memory)

if(QMB_BENCH)
  add_test(NAME timing_host_nao
    COMMAND ${QMB_BENCH} --models nao,baseline --no-geode --reps 7
            --check-models nao --check-host-median-ns ${QMB_BUDGET_HOST_MEDIAN_NS})
  set_tests_properties(timing_host_nao PROPERTIES LABELS timing TIMEOUT 300 RUN_SERIAL ON)
endif()

if(QMB_BENCH AND QMB_GEODE_RUN)
  add_test(NAME budget_geode_nao_worst
    COMMAND ${QMB_BENCH} --models nao --no-host
            --check-models nao --check-geode-worst-ms ${QMB_BUDGET_GEODE_WORST_MS})
  set_tests_properties(budget_geode_nao_worst PROPERTIES LABELS budget TIMEOUT 900)

  # sizes and stack depth are those of the 32-bit Geode build (stack: the
  # deepest qmb_step over the recorded walk, measured on a painted stack)
  add_test(NAME memory_data_nao
    COMMAND ${QMB_BENCH} --models nao --no-host --quiet
            --check-models nao --check-data-bytes ${QMB_BUDGET_DATA_BYTES}
            --check-stack-bytes ${QMB_BUDGET_STACK_BYTES})
  add_test(NAME memory_stack_all
    COMMAND ${QMB_BENCH} --models nao_full,baseline --no-host --quiet
            --check-models nao_full,baseline --check-stack-bytes ${QMB_BUDGET_STACK_BYTES})
  set_tests_properties(memory_data_nao memory_stack_all PROPERTIES LABELS memory TIMEOUT 600)
else()
  message(STATUS "qmb: budget/memory tests of the Geode build skipped (no Geode sub-build)")
endif()
