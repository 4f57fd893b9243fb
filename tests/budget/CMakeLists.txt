# tests/budget: the step, memory and stack budgets (README, "Budgets on the Geode") as ctest assertions.
#   label budget  - Geode LX estimate of the worst step of the default NAO
#                   model over the recorded walk <= 5 ms (deterministic:
#                   instruction counts under QEMU x cost table); the figures
#                   that bound what the estimate ignores (forced iterations,
#                   cold caches, mispredicted branches), the full-body model
#                   and the realistic walk and collision: held at their
#                   measured values + 10 % where the 5 ms target is missed
#                   (tools/bench/README.md has the figures)
#   label timing  - host wall-clock per step, generous margins, best of
#                   several repetitions; qmb's host step time as a ratio to
#                   the leg odometry and to the one-body UKF
#   label memory  - no heap symbol in the library; sizeof(qmb_data) and the
#                   deepest stack use of qmb_step (Geode build) under limits
# Limits (cache variables, so a board or a CI runner can tune them):
set(QMB_BUDGET_GEODE_WORST_MS 5.0 CACHE STRING "nao: Geode estimate, worst step (ms)")
set(QMB_BUDGET_HOST_MEDIAN_NS 250000 CACHE STRING "nao: host median ns per step")
# the bound of the iteration limit (opt.max_iter = 2, opt.max_lin = 1: one
# linearised solve and one chord step), a target: 3.81 ms measured (met), and
# 4.08 with the slip path on every step (met; also held at that + 5 %, 4.3,
# so that the slip path's work cannot grow back unseen: 4.91 when the
# covariance updates still ran over a slipped contact's rows); missed
# targets, held at the measured value + 10 % (recorded walk unless named;
# Geode build -O3, port/toolchain-geode.cmake): all branches mispredicted
# 5.05, cold and all mispredicted at once 5.57; cold caches 4.16 and a
# bimodal predictor's mispredictions 3.81 (met). Before this revision's
# repeated work was taken out (README, "Budgets on the Geode"): worst 3.76,
# bound 4.03, 4.30 with slips
set(QMB_BUDGET_GEODE_BOUND_MS 5.0 CACHE STRING "nao: worst step, all max_iter iterations (ms)")
set(QMB_BUDGET_GEODE_BOUND_SLIP_MS 4.3 CACHE STRING "nao: the same and every foot slipped (ms)")
set(QMB_BUDGET_GEODE_BPRED_MS 5.0 CACHE STRING "nao: worst step, bimodal predictor's misses (ms)")
set(QMB_BUDGET_GEODE_COLD_MS 5.0 CACHE STRING "nao: worst step, caches cold (ms)")
set(QMB_BUDGET_GEODE_BRANCH_MS 5.6 CACHE STRING "nao: worst step, all branches mispredicted (ms)")
set(QMB_BUDGET_GEODE_PESSIMISTIC_MS 6.2 CACHE STRING "nao: worst step, all of the above (ms)")
# nao_full: worst 4.66 ms (goal 2.5: missed), bound 4.93 (goal 5: met, the
# target asserted), cold 5.26 (4.87, 5.28, 5.44 before this revision)
set(QMB_BUDGET_FULL_WORST_MS 5.15 CACHE STRING "nao_full: worst step (ms)")
set(QMB_BUDGET_FULL_BOUND_MS 5.0 CACHE STRING "nao_full: forced-iteration bound (ms)")
set(QMB_BUDGET_FULL_COLD_MS 5.8 CACHE STRING "nao_full: worst step, caches cold (ms)")
# nao on the realistic walk (regress_walk) and the collision (bench_collision):
# worst 3.89 / 3.93 ms, bound 3.89 / 3.93, with slips 4.08 / 4.08 (also held
# at + 5 %, as above) and cold 4.42 / 4.46 (met: the 5 ms target; 4.11 /
# 4.16, 4.31 and 4.63 / 4.67 before this revision)
set(QMB_BUDGET_REAL_WORST_MS 5.0 CACHE STRING "nao, realistic walk and collision: worst step (ms)")
set(QMB_BUDGET_REAL_BOUND_MS 5.0 CACHE STRING "nao, realistic walk and collision: bound (ms)")
set(QMB_BUDGET_REAL_BOUND_SLIP_MS 4.35 CACHE STRING "nao, realistic walk and collision: with slips")
set(QMB_BUDGET_REAL_COLD_MS 5.0 CACHE STRING "nao, realistic walk and collision: cold (ms)")
# the figures of the README's table whose target is met (or that have none),
# held at their measured value + 10 % as well, so that a regression fails
# before it reaches the target: nao, recorded walk, median 2.62 ms, worst
# 3.64, bound 3.81, cold 4.16, bimodal 3.81, instructions 548,240 / 746,329 /
# 777,119 (median / worst / bound); nao_full median 3.64, with slips 5.29,
# bimodal 4.89, instructions 757,222 / 956,669 / 1,003,468; the realistic walk
# and the collision worst and bound 3.89 / 3.93 ms (the limits below were set
# from the last revision's figures, 0-1 % higher)
set(QMB_BUDGET_HOLD_NAO "geode_ms_median=2.9;geode_ms_worst=4.0;geode_ms_bound=4.2;geode_ms_worst_cold=4.6;geode_ms_worst_bpred=4.2;instr_median=610000;instr_worst=832000;instr_bound=867000"
    CACHE STRING "nao, recorded walk: the measured figures + 10 % (KEY=LIMIT list)")
set(QMB_BUDGET_HOLD_FULL "geode_ms_median=4.0;geode_ms_bound_slip=5.85;geode_ms_worst_bpred=5.4;instr_median=842000;instr_worst=1065000;instr_bound=1118000"
    CACHE STRING "nao_full, recorded walk: the measured figures + 10 % (KEY=LIMIT list)")
set(QMB_BUDGET_HOLD_REAL "geode_ms_worst=4.35;geode_ms_bound=4.35"
    CACHE STRING "nao, realistic walk and collision: the measured figures + 10 % (KEY=LIMIT list)")
# host: nao's median step over the leg odometry's (measured 9.1-11.4) and over
# the one-body UKF's (5.0-6.2); wall-clock, so generous
set(QMB_BUDGET_RATIO_LEGODO 20 CACHE STRING "nao: host median / leg odometry's")
set(QMB_BUDGET_RATIO_UKF 12 CACHE STRING "nao: host median / one-body UKF's")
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
  add_test(NAME timing_host_ratio_nao
    COMMAND ${QMB_BENCH} --models nao --no-geode --reps 7 --check-models nao
            --check host_ratio_legodo=${QMB_BUDGET_RATIO_LEGODO}
            --check host_ratio_ukf=${QMB_BUDGET_RATIO_UKF})
  set_tests_properties(timing_host_nao timing_host_ratio_nao PROPERTIES
                       LABELS timing TIMEOUT 300 RUN_SERIAL ON)
endif()

if(QMB_BENCH AND QMB_GEODE_RUN)
  foreach(h NAO FULL REAL)
    set(hold_${h})
    foreach(c ${QMB_BUDGET_HOLD_${h}})
      list(APPEND hold_${h} --check ${c})
    endforeach()
  endforeach()
  # the target: warm caches, the recorded walk, the worst step and its x87
  # latency range (add/mul 3/4 .. 6/11 cycles: the high end)
  add_test(NAME budget_geode_nao_worst
    COMMAND ${QMB_BENCH} --models nao --no-host --no-forced
            --check-models nao --check-geode-worst-ms ${QMB_BUDGET_GEODE_WORST_MS}
            --check geode_ms_range=${QMB_BUDGET_GEODE_WORST_MS})
  # what the estimate ignores, bounded (missed: held at measured + 10 %)
  add_test(NAME budget_geode_nao_bounds
    COMMAND ${QMB_BENCH} --models nao --no-host --quiet --check-models nao
            --check geode_ms_bound=${QMB_BUDGET_GEODE_BOUND_MS}
            --check geode_ms_bound_slip=${QMB_BUDGET_GEODE_BOUND_SLIP_MS}
            --check geode_ms_worst_cold=${QMB_BUDGET_GEODE_COLD_MS}
            --check geode_ms_worst_branch=${QMB_BUDGET_GEODE_BRANCH_MS}
            --check geode_ms_worst_bpred=${QMB_BUDGET_GEODE_BPRED_MS}
            --check geode_ms_worst_pessimistic=${QMB_BUDGET_GEODE_PESSIMISTIC_MS}
            ${hold_NAO})
  add_test(NAME budget_geode_nao_full
    COMMAND ${QMB_BENCH} --models nao_full --no-host --quiet --check-models nao_full
            --check geode_ms_worst=${QMB_BUDGET_FULL_WORST_MS}
            --check geode_ms_bound=${QMB_BUDGET_FULL_BOUND_MS}
            --check geode_ms_worst_cold=${QMB_BUDGET_FULL_COLD_MS}
            ${hold_FULL})
  foreach(w regress_walk bench_collision)
    add_test(NAME budget_geode_nao_${w}
      COMMAND ${QMB_BENCH} --models nao --no-host --quiet --check-models nao
              --walk ${PROJECT_SOURCE_DIR}/tests/data/${w}.qmbsdmp
              --check geode_ms_worst=${QMB_BUDGET_REAL_WORST_MS}
              --check geode_ms_bound=${QMB_BUDGET_REAL_BOUND_MS}
              --check geode_ms_bound_slip=${QMB_BUDGET_REAL_BOUND_SLIP_MS}
              --check geode_ms_worst_cold=${QMB_BUDGET_REAL_COLD_MS}
              ${hold_REAL})
  endforeach()
  set_tests_properties(budget_geode_nao_worst budget_geode_nao_bounds budget_geode_nao_full
                       budget_geode_nao_regress_walk budget_geode_nao_bench_collision
                       PROPERTIES LABELS budget TIMEOUT 900)

  # sizes and stack depth are those of the 32-bit Geode build (stack: the
  # deepest qmb_step over the recorded walk, measured on a painted stack)
  add_test(NAME memory_data_nao
    COMMAND ${QMB_BENCH} --models nao --no-host --no-forced --quiet
            --check-models nao --check-data-bytes ${QMB_BUDGET_DATA_BYTES}
            --check-stack-bytes ${QMB_BUDGET_STACK_BYTES})
  add_test(NAME memory_stack_all
    COMMAND ${QMB_BENCH} --models nao_full,baseline --no-host --no-forced --quiet
            --check-models nao_full,baseline --check-stack-bytes ${QMB_BUDGET_STACK_BYTES})
  set_tests_properties(memory_data_nao memory_stack_all PROPERTIES LABELS memory TIMEOUT 600)
else()
  message(STATUS "qmb: budget/memory tests of the Geode build skipped (no Geode sub-build)")
endif()
