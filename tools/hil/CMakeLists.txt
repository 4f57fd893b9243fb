# Host-in-the-loop tools: the estimator node (qmb-estimator), the evaluator
# (qmb-eval, with the plot script qmb_plot.py), the one-command runner
# (qmb-hil, a shell script generated into the top of the build tree) and the
# summary of its scenario suites (qmb_suite.py).
find_program(QMB_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT QMB_SYSTEM_PYTHON)
  set(QMB_SYSTEM_PYTHON /usr/bin/python3)
endif()

# evaluator: LCM log -> errors.csv, report.json (cJSON), comparison table
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
set(QMB_EVAL_SOURCES qmb_eval.c eval_log.c eval_metrics.c eval_output.c)
add_executable(qmb-eval ${QMB_EVAL_SOURCES})
target_link_libraries(qmb-eval PRIVATE qmb_lcm qmb_toolcommon PkgConfig::CJSON m)
target_compile_options(qmb-eval PRIVATE ${QMB_WARNINGS})

# estimator node: needs the library and the generated NAO tables. It runs
# every model set the build provides (est_models.c: nao, nao_full, nao_v5), so it is
# built with the full-body capacities (qmb_full) and compiles the generated
# tables with them (qmb_est_models, also used by qmb-replay).
if(TARGET qmb_full AND QMB_GENERATED_MODEL_SOURCES_NAO AND QMB_GENERATED_MODEL_SOURCES_NAO_FULL)
  set(_tables ${QMB_GENERATED_MODEL_SOURCES_NAO} ${QMB_GENERATED_MODEL_SOURCES_NAO_FULL}
              ${QMB_GENERATED_MODEL_SOURCES_NAO_V5})
  set_source_files_properties(${_tables} PROPERTIES GENERATED TRUE)
  add_library(qmb_est_models STATIC est_models.c est_pose.c ${_tables})
  target_include_directories(qmb_est_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                   ${QMB_GENERATED_MODEL_DIR})
  target_link_libraries(qmb_est_models PUBLIC qmb_full qmb_toolcommon m)
  target_compile_options(qmb_est_models PRIVATE ${QMB_WARNINGS})
  if(TARGET qmb_models_generated)
    add_dependencies(qmb_est_models qmb_models_generated)
  endif()

  add_library(qmb_est_core STATIC est_core.c est_diag.c est_filters.c est_lcm.c est_seq.c)
  target_link_libraries(qmb_est_core PUBLIC qmb_est_models qmb_legodo_full qmb_lcm qmb_port
                                            qmb_toolcommon m)
  target_compile_options(qmb_est_core PRIVATE ${QMB_WARNINGS})

  add_executable(qmb-estimator qmb_estimator.c)
  target_link_libraries(qmb-estimator PRIVATE qmb_est_core)
  target_compile_options(qmb-estimator PRIVATE ${QMB_WARNINGS})
  set(QMB_HIL_ESTIMATOR $<TARGET_FILE:qmb-estimator>)
else()
  message(STATUS "qmb-estimator: the library or the generated NAO model tables are missing; not built")
  set(QMB_HIL_ESTIMATOR "")
endif()

if(TARGET qmb-sim)
  set(QMB_HIL_SIM $<TARGET_FILE:qmb-sim>)
else()
  set(QMB_HIL_SIM "")
endif()

# the runner: tool paths baked in at generate time
set(QMB_HIL_EVAL $<TARGET_FILE:qmb-eval>)
set(QMB_HIL_PLOT ${CMAKE_CURRENT_SOURCE_DIR}/qmb_plot.py CACHE INTERNAL "plot script")
set(QMB_HIL_SUITE ${CMAKE_CURRENT_SOURCE_DIR}/qmb_suite.py CACHE INTERNAL "suite summary script")
configure_file(qmb-hil.in ${CMAKE_CURRENT_BINARY_DIR}/qmb-hil.gen @ONLY)
# build/qmb-hil and build/tools/hil/qmb-hil (the same script)
foreach(_dir ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  file(GENERATE OUTPUT ${_dir}/qmb-hil
       INPUT ${CMAKE_CURRENT_BINARY_DIR}/qmb-hil.gen
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
endforeach()
set(QMB_HIL_RUNNER ${PROJECT_BINARY_DIR}/qmb-hil CACHE INTERNAL "host-in-the-loop runner")

# qmb-estimator-asan: the node, its LCM codecs and the checked decoders built
# with AddressSanitizer (leaks, overflows), for the tests on hostile input
# (tests/hil). Not installed; off with -DQMB_ASAN_TESTS=OFF.
option(QMB_ASAN_TESTS "build AddressSanitizer copies of qmb-estimator and qmb-eval for the tests" ON)
if(QMB_ASAN_TESTS AND TARGET qmb-estimator AND CMAKE_C_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${QMB_LCM_GEN_SOURCES} PROPERTIES GENERATED TRUE COMPILE_OPTIONS -w)
  add_executable(qmb-estimator-asan qmb_estimator.c est_core.c est_diag.c est_filters.c est_lcm.c
                                    est_seq.c ${QMB_LCM_SOURCES})
  add_dependencies(qmb-estimator-asan qmb_lcm)
  target_include_directories(qmb-estimator-asan BEFORE PRIVATE ${QMB_LCM_INCLUDE_DIRS})
  target_link_libraries(qmb-estimator-asan PRIVATE qmb_est_models qmb_legodo_full qmb_port
                                                   qmb_toolcommon ${LCM_LIBRARY} m)
  target_compile_options(qmb-estimator-asan PRIVATE -fsanitize=address -fno-omit-frame-pointer -g)
  target_link_options(qmb-estimator-asan PRIVATE -fsanitize=address)
endif()

# qmb-eval-asan: the evaluator with AddressSanitizer (leaks included) and
# UBSan, for the tests on damaged logs (tests/hil, label cli)
if(QMB_ASAN_TESTS AND CMAKE_C_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${QMB_LCM_GEN_SOURCES} PROPERTIES GENERATED TRUE COMPILE_OPTIONS -w)
  add_executable(qmb-eval-asan ${QMB_EVAL_SOURCES} ../common/qmb_tool.c ${QMB_LCM_SOURCES})
  add_dependencies(qmb-eval-asan qmb_lcm)
  target_include_directories(qmb-eval-asan BEFORE PRIVATE ${QMB_LCM_INCLUDE_DIRS})
  target_include_directories(qmb-eval-asan PRIVATE ../common)
  target_link_libraries(qmb-eval-asan PRIVATE PkgConfig::CJSON ${LCM_LIBRARY} m)
  target_compile_options(qmb-eval-asan PRIVATE ${QMB_WARNINGS} -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(qmb-eval-asan PRIVATE -fsanitize=address,undefined)
endif()
