# Host-in-the-loop tests (ctest label "integration").
#  hil_eval_synth       the evaluator on a synthetic log with known errors
#  hil_walk             experiment 1 end to end through qmb-hil
#  hil_collision        experiment 2 end to end, checked against the walk run
set(QMB_TEST_PYTHON /usr/bin/python3)

add_executable(hil_synth_log hil_synth_log.c)
target_link_libraries(hil_synth_log PRIVATE qmb_lcm m)
target_compile_options(hil_synth_log PRIVATE ${QMB_WARNINGS})

set(_synth ${CMAKE_CURRENT_BINARY_DIR}/synth)
add_test(NAME hil_eval_synth
  COMMAND sh -c "rm -rf '${_synth}' && mkdir -p '${_synth}' && \
'$<TARGET_FILE:hil_synth_log>' '${_synth}/synth.lcmlog' && \
'$<TARGET_FILE:qmb-eval>' --out '${_synth}' '${_synth}/synth.lcmlog' && \
'${QMB_TEST_PYTHON}' '${QMB_HIL_PLOT}' '${_synth}' && \
'${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_eval_synth.py' '${_synth}' --plots")
set_tests_properties(hil_eval_synth PROPERTIES LABELS integration TIMEOUT 60)
