# regress_step.cmake - qmb-regress-step (regress_step.c: QMB-UKF with the default NAO table
# on a sensor dump), for the host build (tests/regress) and the Geode cross build
# (tools/geode/target). qmb_regress_add_step([STATIC]): STATIC links it statically and non-PIE,
# as the Geode's programs are. Needs the generated NAO table (QMB_GENERATED_MODEL_SOURCES_NAO
# or the target qmb_model_nao); without it nothing is added.
set(QMB_REGRESS_DIR ${CMAKE_CURRENT_LIST_DIR})

function(qmb_regress_add_step)
  cmake_parse_arguments(R "STATIC" "" "" ${ARGN})
  set(root ${QMB_REGRESS_DIR}/../..)
  set(src ${QMB_REGRESS_DIR}/regress_step.c ${QMB_REGRESS_DIR}/regress_csv.c
          ${root}/tools/bench/bench_walk.c)
  if(TARGET qmb_model_nao AND TARGET qmb_toolcommon)
    set(libs qmb_model_nao qmb_toolcommon)
  elseif(QMB_GENERATED_MODEL_SOURCES_NAO)
    set_source_files_properties(${QMB_GENERATED_MODEL_SOURCES_NAO} PROPERTIES GENERATED TRUE)
    list(APPEND src ${QMB_GENERATED_MODEL_SOURCES_NAO} ${root}/tools/common/qmb_tool.c)
    list(GET QMB_GENERATED_MODEL_SOURCES_NAO 0 g0)
    get_filename_component(gdir ${g0} DIRECTORY)
    set(libs qmb)
  else()
    return()
  endif()
  add_executable(qmb-regress-step ${src})
  target_include_directories(qmb-regress-step PRIVATE ${root}/tools/bench ${root}/tools/sim
                             ${root}/tools/common ${QMB_REGRESS_DIR} ${gdir})
  # QMB_WARNINGS of the top level (the Geode tree does not see it: the same list)
  set(warn -Wall -Wextra -Wpedantic -Werror -Wvla -Wshadow -Wstrict-prototypes
      -Wmissing-prototypes -Wdouble-promotion -Wformat=2)
  target_compile_options(qmb-regress-step PRIVATE ${warn})
  target_link_libraries(qmb-regress-step PRIVATE ${libs} qmb m)
  if(TARGET qmb_models_generated)
    add_dependencies(qmb-regress-step qmb_models_generated)
  endif()
  if(R_STATIC)
    target_link_options(qmb-regress-step PRIVATE -static -no-pie)
  endif()
endfunction()
