# Replay regression (README.md): recorded simulator logs (tests/data/regress_*.lcmlog.gz),
# rerun through qmb-replay, compared with the stored references in ref/ (label regress).
# cmake --build BUILD --target regress_update rewrites the references.
if(TARGET qmb-replay)
  add_executable(qmb-regress-dump regress_dump.c regress_csv.c)
  target_link_libraries(qmb-regress-dump PRIVATE qmb_lcm qmb_toolcommon)
  target_compile_options(qmb-regress-dump PRIVATE ${QMB_WARNINGS})

  set(_regress_names walk collision)
  # tolerances of the Geode build: compare.py's TOLERANCES times this (README.md)
  set(QMB_REGRESS_GEODE_SCALE 10)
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
  # the library alone on the walk's sensor dump (regress_step.c), host and Geode
  include(${CMAKE_CURRENT_SOURCE_DIR}/regress_step.cmake)
  qmb_regress_add_step()
  set(_step_args --name step_walk --log ${PROJECT_SOURCE_DIR}/tests/data/regress_walk.qmbsdmp
      --start-pose-file ${PROJECT_SOURCE_DIR}/tests/data/regress_walk.start
      --ref ${CMAKE_CURRENT_SOURCE_DIR}/ref --every 10
      --regen "cmake --build ${CMAKE_BINARY_DIR} --target regress_update")
  add_test(NAME regress_step
    COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${_step_args}
            --step $<TARGET_FILE:qmb-regress-step> --work ${CMAKE_CURRENT_BINARY_DIR}/step)
  set_tests_properties(regress_step PROPERTIES LABELS regress TIMEOUT 120)
  list(APPEND _regress_update
    COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${_step_args}
            --step $<TARGET_FILE:qmb-regress-step> --work ${CMAKE_CURRENT_BINARY_DIR}/step --update)
  if(QMB_GEODE_BIN_DIR AND QMB_QEMU_I386 AND QMB_GENERATED_MODEL_SOURCES_NAO)
    # the same program of the Geode build (i586/x87) under QEMU against the host's references
    add_test(NAME regress_geode
      COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${_step_args}
              --step "${QMB_QEMU_I386} -cpu pentium2 -L / ${QMB_GEODE_BIN_DIR}/qmb-regress-step"
              --tol-scale ${QMB_REGRESS_GEODE_SCALE} --work ${CMAKE_CURRENT_BINARY_DIR}/geode)
    set_tests_properties(regress_geode PROPERTIES LABELS "regress;geode" TIMEOUT 120)
  endif()

  # the comparison itself: changed copies of the references must fail, with the field and step
  add_test(NAME regress_selftest
    COMMAND ${QMB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/selftest.py
            ${CMAKE_CURRENT_SOURCE_DIR}/ref walk)
  set_tests_properties(regress_selftest PROPERTIES LABELS regress TIMEOUT 60)
  add_custom_target(regress_update ${_regress_update}
    DEPENDS qmb-replay qmb-regress-dump qmb-estimator qmb-eval qmb-regress-step
    COMMENT "replay regression: rewriting tests/regress/ref" VERBATIM)
endif()
