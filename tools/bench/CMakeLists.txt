# tools/bench: qmb-bench, the step benchmark (host ns, Geode estimate,
# sizeof(qmb_data), stack depth) over a recorded walk. See qmb_bench.py.
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_targets.cmake)
qmb_bench_add_runners()

find_program(QMB_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
# the recorded walk replayed by default: 3 s of qmb-sim's walk (seed 1),
# single and double support (override with -DQMB_BENCH_WALK=FILE)
if(NOT QMB_BENCH_WALK)
  set(QMB_BENCH_WALK ${PROJECT_SOURCE_DIR}/tests/data/nao_walk.qmbsdmp)
endif()
set(cfg ${CMAKE_CURRENT_BINARY_DIR}/qmb-bench.json)
file(GENERATE OUTPUT ${cfg} CONTENT "{
 \"host_run\": \"$<TARGET_FILE:qmb-bench-run>\",
 \"host_run_full\": \"$<TARGET_FILE:qmb-bench-run-full>\",
 \"geode_run\": \"${QMB_GEODE_RUN}\",
 \"geode_run_full\": \"${QMB_GEODE_RUN_FULL}\",
 \"geode_lib\": \"${QMB_GEODE_BIN_DIR}/qmb/src/libqmb.a\",
 \"geode_lib_full\": \"${QMB_GEODE_BIN_DIR}/qmb/src/libqmb_full.a\",
 \"geode_su\": \"${QMB_GEODE_BIN_DIR}/qmb/src/CMakeFiles/qmb.dir\",
 \"geode_su_full\": \"${QMB_GEODE_BIN_DIR}/qmb/src/CMakeFiles/qmb_full.dir\",
 \"stack_usage\": \"${CMAKE_CURRENT_SOURCE_DIR}/stack_usage.py\",
 \"plugin\": \"$<TARGET_FILE:qmb_icount>\",
 \"geode_estimate\": \"${QMB_GEODE_ESTIMATE}\",
 \"cost_table\": \"${QMB_GEODE_COST_TABLE}\",
 \"walk\": \"${QMB_BENCH_WALK}\"
}
")
# the executable qmb-bench in the build tree
set(QMB_BENCH ${CMAKE_BINARY_DIR}/qmb-bench CACHE INTERNAL "")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/qmb-bench.sh
"#!/bin/sh\nexec ${QMB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/qmb_bench.py --config ${cfg} \"$@\"\n")
file(COPY ${CMAKE_CURRENT_BINARY_DIR}/qmb-bench.sh DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/tmp
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
file(RENAME ${CMAKE_CURRENT_BINARY_DIR}/tmp/qmb-bench.sh ${QMB_BENCH})
