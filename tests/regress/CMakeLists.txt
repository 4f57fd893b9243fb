# Replay regression (README.md): recorded simulator logs (tests/data/regress_*.lcmlog.gz),
# rerun through qmb-replay, compared with the stored references in ref/ (label regress).
# cmake --build BUILD --target regress_update rewrites the references.
if(TARGET qmb-replay)
  add_executable(qmb-regress-dump regress_dump.c)
  target_link_libraries(qmb-regress-dump PRIVATE qmb_lcm qmb_toolcommon)
  target_compile_options(qmb-regress-dump PRIVATE ${QMB_WARNINGS})

  set(_regress_names walk collision)
  set(_regress_args
    --replay $<TARGET_FILE:qmb-replay> --dump $<TARGET_FILE:qmb-regress-dump>
    --ref ${CMAKE_CURRENT_SOURCE_DIR}/ref --every 10
    --regen "cmake --build ${CMAKE_BINARY_DIR} --target regress_update")
  set(_regress_update "")
  foreach(n ${_regress_names})
    set(_one --name ${n} --log ${PROJECT_SOURCE_DIR}/tests/data/regress_${n}.lcmlog.gz
             --work ${CMAKE_CURRENT_BINARY_DIR}/${n} ${_regress_args})
    add_test(NAME regress_${n}
      COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${_one})
    set_tests_properties(regress_${n} PROPERTIES LABELS regress TIMEOUT 120)
    list(APPEND _regress_update
      COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${_one} --update)
  endforeach()
  # the comparison itself: changed copies of the references must fail, with the field and step
  add_test(NAME regress_selftest
    COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/selftest.py
            ${CMAKE_CURRENT_SOURCE_DIR}/ref walk)
  set_tests_properties(regress_selftest PROPERTIES LABELS regress TIMEOUT 60)
  add_custom_target(regress_update ${_regress_update}
    DEPENDS qmb-replay qmb-regress-dump qmb-estimator qmb-eval
    COMMENT "replay regression: rewriting tests/regress/ref" VERBATIM)
endif()
