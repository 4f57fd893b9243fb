# bench_targets.cmake - the benchmark's replay programs, for the host build
# (tools/bench) and the Geode cross build (tools/geode/target).
#
# qmb_bench_add_runners([STATIC]) adds
#   qmb-bench-run       default capacities (library qmb):      nao, baseline
#   qmb-bench-run-full  full-body capacities (library qmb_full): nao_full
# with the generated model tables when QMB_GENERATED_MODEL_SOURCES_NAO(_FULL)
# name existing or to-be-generated files, else the hand-made models of
# bench_model_synth.c. STATIC links them statically and non-PIE (the Geode
# instruction counter maps addresses straight onto objdump -d, libm included).
set(QMB_BENCH_DIR ${CMAKE_CURRENT_LIST_DIR})

function(qmb_bench_add_runners)
  cmake_parse_arguments(B "STATIC" "" "" ${ARGN})
  set(warn -Wall -Wextra -Wpedantic -Werror -Wvla -Wshadow -Wstrict-prototypes
      -Wmissing-prototypes -Wdouble-promotion -Wformat=2)
  foreach(v default full)
    if(v STREQUAL "default")
      set(exe qmb-bench-run)
      set(lib qmb)
      set(gen "${QMB_GENERATED_MODEL_SOURCES_NAO}")
      set(def BENCH_DEFAULT_MODELS)
    else()
      set(exe qmb-bench-run-full)
      set(lib qmb_full)
      set(gen "${QMB_GENERATED_MODEL_SOURCES_NAO_FULL}")
      set(def BENCH_FULL_MODELS)
    endif()
    if(gen AND NOT QMB_BENCH_SYNTHETIC_MODELS)
      set(models ${QMB_BENCH_DIR}/bench_model_gen.c ${gen})
      set_source_files_properties(${gen} PROPERTIES GENERATED TRUE)
    else()
      set(models ${QMB_BENCH_DIR}/bench_model_synth.c)
    endif()
    add_executable(${exe} ${QMB_BENCH_DIR}/qmb_bench_run.c ${QMB_BENCH_DIR}/bench_walk.c ${models})
    # strict option parsing: the host tools' helpers (the Geode tree builds
    # no host tools: there they are compiled in)
    if(TARGET qmb_toolcommon)
      target_link_libraries(${exe} PRIVATE qmb_toolcommon)
    else()
      target_sources(${exe} PRIVATE ${QMB_BENCH_DIR}/../common/qmb_tool.c)
      target_include_directories(${exe} PRIVATE ${QMB_BENCH_DIR}/../common)
    endif()
    target_compile_definitions(${exe} PRIVATE ${def})
    # the walk file format: the simulator's sensor dump
    target_include_directories(${exe} PRIVATE ${QMB_BENCH_DIR}/../sim)
    target_compile_options(${exe} PRIVATE ${warn})
    if(gen AND NOT QMB_BENCH_SYNTHETIC_MODELS)
      list(GET gen 0 g0)
      get_filename_component(gdir ${g0} DIRECTORY)
      target_include_directories(${exe} PRIVATE ${gdir})
      if(TARGET qmb_models_generated)
        add_dependencies(${exe} qmb_models_generated)
      endif()
    endif()
    target_link_libraries(${exe} PRIVATE ${lib} qmb_port m)
    # the leg odometry of the same library build (host build only): the
    # kinematic baseline timed beside qmb_step (--legodo)
    if(v STREQUAL "default")
      set(lo qmb_legodo)
    else()
      set(lo qmb_legodo_full)
    endif()
    if(TARGET ${lo})
      target_link_libraries(${exe} PRIVATE ${lo})
      target_compile_definitions(${exe} PRIVATE BENCH_HAVE_LEGODO)
    endif()
    if(B_STATIC)
      target_link_options(${exe} PRIVATE -static -no-pie)
    endif()
  endforeach()
endfunction()
