# Fuzzing (README.md here): four harnesses, each built twice.
#  - here, with the main build's compiler: fuzz_<h>_replay, a plain program
#    that replays a corpus (ctest fuzz_corpus_<h>: the seeds in corpus/<h>),
#    and fuzz_<h>_strict, the same without the known-open masks (ctest
#    fuzz_known_<item>: the inputs in regress/<item> must still fail while
#    the item is listed in QMB_FUZZ_OPEN, and pass once it is fixed);
#  - in the clang sub-build build/fuzz (libfuzzer/CMakeLists.txt):
#    fuzz_<h> with -fsanitize=fuzzer,address,undefined (ctest fuzz_run_<h>:
#    a short run from the seeds) and fuzz_<h>_cov (ctest fuzz_coverage: the
#    coverage of src/ reached by the seeds and the short runs).
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz_common.cmake)
qmb_fuzz_common(ROOT ${PROJECT_SOURCE_DIR} OUT ${CMAKE_CURRENT_BINARY_DIR})

# Known open violations of the contract by the library (issue 12). While an
# item is listed the harnesses do not feed its trigger (fuzz_util.h) and
# fuzz_known_<item> expects its regression inputs to fail; delete the item
# when the library is fixed, and fuzz_known_<item> becomes an ordinary
# regression test.
#   tiny_dt       any dt > 0 is accepted and differenced encoder rates are
#                 not bounded (only given ones): dt 0.42 ms after an encoder
#                 jump gives a foot 12,000 rad/s, dt 1e-300 s a non-finite
#                 CoM velocity, with status >= 0 (qmb_step)
#   absurd_state  finite absurd poses and states (1e300 m) are accepted by
#                 qmb_reset and qmb_set_body; the CoM becomes infinite
#   fk_index      qmb_forward_kinematics / qmb_kinematic_com index the model
#                 with unchecked parent, child and encoder indices (SEGV)
#   model_absurd_real  qmb_model_check accepts finite absurd reals (a joint
#                 anchor 7e274 m from its body, hinge scales up to 1e308);
#                 qmb_reset then places bodies at absurd or NaN poses
set(QMB_FUZZ_OPEN)
set(fuzz_open_defs "")
foreach(o ${QMB_FUZZ_OPEN})
  string(TOUPPER ${o} O)
  list(APPEND fuzz_open_defs QMB_FUZZ_OPEN_${O})
endforeach()
# regress/<item>: which harness replays it
set(fuzz_regress_tiny_dt step)
set(fuzz_regress_absurd_state reset)
set(fuzz_regress_fk_index model)
set(fuzz_regress_model_absurd_real model)
set(fuzz_regress_ekf_fast_turn step)
set(fuzz_regress_set_body_singular reset)

foreach(h ${QMB_FUZZ_HARNESSES})
  foreach(v replay strict)
    set(t fuzz_${h}_${v})
    if(h STREQUAL lcm)
      add_executable(${t} fuzz_lcm.c replay_main.c)
      target_link_libraries(${t} PRIVATE qmb_lcm)
    else()
      add_executable(${t} fuzz_${h}.c fuzz_util.c replay_main.c)
      target_link_libraries(${t} PRIVATE qmb_model_nao qmb m)
    endif()
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
    target_compile_options(${t} PRIVATE ${QMB_WARNINGS} -Wno-double-promotion)
    target_compile_definitions(${t} PRIVATE ${QMB_FUZZ_DEFINITIONS})
    if(v STREQUAL replay)
      target_compile_definitions(${t} PRIVATE ${fuzz_open_defs})
    endif()
  endforeach()
  add_test(NAME fuzz_corpus_${h}
           COMMAND fuzz_${h}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h})
  set_tests_properties(fuzz_corpus_${h} PROPERTIES LABELS "fuzz;fuzz_corpus" TIMEOUT 120)
endforeach()

file(GLOB items LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/regress
     ${CMAKE_CURRENT_SOURCE_DIR}/regress/*)
foreach(item ${items})
  set(h ${fuzz_regress_${item}})
  if(NOT h)
    message(FATAL_ERROR "tests/fuzz/regress/${item}: set fuzz_regress_${item} to its harness")
  endif()
  set(dir ${CMAKE_CURRENT_SOURCE_DIR}/regress/${item})
  if(item IN_LIST QMB_FUZZ_OPEN)
    add_test(NAME fuzz_known_${item} COMMAND fuzz_${h}_strict --expect-fail ${dir})
  else()
    add_test(NAME fuzz_known_${item} COMMAND fuzz_${h}_strict ${dir})
  endif()
  set_tests_properties(fuzz_known_${item} PROPERTIES LABELS "fuzz;fuzz_corpus" TIMEOUT 120)
endforeach()

add_executable(fuzz_make_seeds make_seeds.c)
target_link_libraries(fuzz_make_seeds PRIVATE qmb_lcm)
target_compile_options(fuzz_make_seeds PRIVATE ${QMB_WARNINGS})

# --- the libFuzzer sub-build (clang) -------------------------------------
if(NOT QMB_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  find_program(QMB_CLANG NAMES clang clang-14)
  set(fuzz_ok OFF)
  if(QMB_CLANG)
    set(probe ${CMAKE_CURRENT_BINARY_DIR}/probe)
    file(WRITE ${probe}/p.c
         "#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n);\n"
         "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n")
    execute_process(COMMAND ${QMB_CLANG} -fsanitize=fuzzer,address,undefined p.c -o p
                    WORKING_DIRECTORY ${probe} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(fuzz_ok ON)
    endif()
  endif()
  set(fuzz_dir ${CMAKE_BINARY_DIR}/fuzz)
  if(fuzz_ok AND QMB_GENERATED_MODEL_SOURCES_NAO AND TARGET qmb_lcm)
    include(ExternalProject)
    string(REPLACE ";" "|" model_srcs "${QMB_GENERATED_MODEL_SOURCES_NAO}")
    string(REPLACE ";" "|" open "${QMB_FUZZ_OPEN}")
    ExternalProject_Add(qmb_fuzz
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/libfuzzer
      BINARY_DIR ${fuzz_dir}
      LIST_SEPARATOR "|"
      CMAKE_ARGS -DCMAKE_C_COMPILER=${QMB_CLANG} -DCMAKE_BUILD_TYPE=
                 -DQMB_MODEL_SOURCES=${model_srcs}
                 -DQMB_MODEL_INCLUDE=${QMB_GENERATED_MODEL_DIR}
                 -DQMB_LCM_GEN_DIR=${CMAKE_BINARY_DIR}/lcm_types/gen
                 -DQMB_FUZZ_OPEN=${open}
      BUILD_ALWAYS ON
      INSTALL_COMMAND ""
      DEPENDS qmb_models_generated qmb_lcm
      USES_TERMINAL_BUILD ON)
    set(QMB_FUZZ_SECONDS 20 CACHE STRING "seconds of each short libFuzzer run (ctest -L fuzz)")
    set(work ${fuzz_dir}/work)
    foreach(h ${QMB_FUZZ_HARNESSES})
      add_test(NAME fuzz_run_${h}
        COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${fuzz_dir}/fuzz_${h}
                ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h} ${work}/${h} ${QMB_FUZZ_SECONDS} -seed=1)
      set_tests_properties(fuzz_run_${h} PROPERTIES LABELS fuzz TIMEOUT 300
                           FIXTURES_SETUP fuzz_runs)
    endforeach()
    add_test(NAME fuzz_coverage
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_coverage.sh ${fuzz_dir}
              ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/corpus ${work})
    set_tests_properties(fuzz_coverage PROPERTIES LABELS fuzz TIMEOUT 300
                         FIXTURES_REQUIRED fuzz_runs)
  else()
    qmb_unavailable_test(fuzz_libfuzzer fuzz "no libFuzzer sub-build (needs clang with libFuzzer: \
clang, libclang-rt-14-dev); ctest fuzz_libfuzzer fails")
  endif()
endif()
