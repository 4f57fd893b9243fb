# qmb-gen tests (label gen): the generated tables against MuJoCo.
find_package(mujoco REQUIRED)

set(gen_models ${CMAKE_CURRENT_SOURCE_DIR}/models)
set(gen_out ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_tmp ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${gen_out} ${gen_tmp})

# qmb_gen_test(NAME <exe> LIBS <libs...> DEFS <definitions...> [SOURCES <extra...>])
function(qmb_gen_test)
  cmake_parse_arguments(T "" "NAME" "LIBS;DEFS;SOURCES" ${ARGN})
  add_executable(${T_NAME} test_gen.c ref_kin.c ${T_SOURCES})
  target_compile_options(${T_NAME} PRIVATE ${QMB_WARNINGS})
  target_compile_definitions(${T_NAME} PRIVATE ${T_DEFS}
    QMB_GEN_TEST_NAO_XML="${QMB_NAO_XML}"
    QMB_GEN_TEST_MODEL_DIR="${gen_models}"
    QMB_GEN_TEST_MODEL_XML="${gen_models}/gen_test.xml"
    QMB_GEN_TEST_TMP="${gen_tmp}"
    QMB_GEN_EXE="$<TARGET_FILE:qmb-gen>")
  target_include_directories(${T_NAME} PRIVATE ${gen_out})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} qmb_toolcommon mujoco::mujoco PkgConfig::CHECK m)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  set_tests_properties(${T_NAME} PROPERTIES LABELS gen TIMEOUT 300)
endfunction()

# models of our own, unlike the NAO: gen_test.xml (rotated frames, refs,
# scaled equality), hinges 5 cm apart, hinges off their body origins, a URDF
# held to "world" by a fixed joint (prepared by qmb-gen; the test loads the
# prepared file, exactly what the generator loaded)
set(gen_test_xml ${gen_models}/gen_test.xml)
set(gen_test_srcs)
foreach(spec
    "gen_test|gen_test.xml|--bodies|base,arm,fore|--contact|sole_a:fsr_a_|--gyro-axes|xyz|--opt|max_iter=3|--opt|project_vel=0|--opt|comp_joint_pos=2.5e-9|--set|arm.angacc_std=33"
    "gen_test_b|gen_test.xml|--bodies|base,imu_mount,sh2,fore,u1,u2|--contact|sole_a:fsr_a_"
    "gen_test_root|gen_test.xml|--bodies|base|--no-contacts"
    "gen_offsets|offset_axes.xml|--bodies|base,tip|--imu-site|none|--no-contacts"
    "gen_jntpos|jntpos.xml|--bodies|base,tip|--imu-site|none|--no-contacts"
    "gen_world_fixed|world_fixed.urdf|--bodies|base_link,leg|--no-contacts|--save-prepared|${gen_out}/world_fixed_prepared.urdf")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 name)
  list(GET spec 1 model)
  list(REMOVE_AT spec 0 1)
  set(extra)
  if(name STREQUAL "gen_world_fixed")
    set(extra ${gen_out}/world_fixed_prepared.urdf)
  endif()
  add_custom_command(
    OUTPUT ${gen_out}/qmb_model_${name}.c ${gen_out}/qmb_model_${name}.h ${extra}
    COMMAND qmb-gen --name ${name} ${spec} --out-dir ${gen_out} ${gen_models}/${model}
    DEPENDS qmb-gen ${gen_models}/${model}
    COMMENT "qmb-gen: ${model} -> qmb_model_${name}.c"
    VERBATIM)
  list(APPEND gen_test_srcs ${gen_out}/qmb_model_${name}.c)
endforeach()
set(models_defs QMB_GEN_TEST_MODELS
    QMB_GEN_TEST_WORLD_FIXED_PREPARED="${gen_out}/world_fixed_prepared.urdf")
if(EXISTS ${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml)
  # MuJoCo's 18 sample models (libmujoco-samples)
  list(APPEND models_defs QMB_GEN_TEST_SAMPLES_DIR="${QMB_MUJOCO_MODELS}")
else()
  message(STATUS "tests/gen: no MuJoCo sample models (libmujoco-samples): no sample test")
endif()
qmb_gen_test(NAME test_gen_models LIBS qmb DEFS ${models_defs} SOURCES ${gen_test_srcs})
add_dependencies(test_gen_models qmb-gen)

# the NAO tables of tools/gen
if(TARGET qmb_model_nao)
  qmb_gen_test(NAME test_gen_nao LIBS qmb_model_nao DEFS QMB_GEN_TEST_NAO)
endif()
if(TARGET qmb_model_nao_full)
  qmb_gen_test(NAME test_gen_nao_full LIBS qmb_model_nao_full DEFS QMB_GEN_TEST_NAO_FULL)
endif()

# the robots of tools/gen/robots, each linked with the library build its
# generated capacities header sizes
if(TARGET qmb_model_humanoid)
  qmb_gen_test(NAME test_gen_humanoid LIBS qmb_model_humanoid DEFS QMB_GEN_TEST_HUMANOID
    QMB_GEN_TEST_HUMANOID_XML="${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml")
endif()
if(TARGET qmb_model_op3)
  # the same robot with its hinge offsets merged into points: an approximation
  qmb_add_robot(NAME op3_approx MODEL ${QMB_GEN_ROBOTS}/op3_like.urdf LIBRARY qmb_op3
    DEPENDS ${QMB_GEN_ROBOTS}/op3_like.qmbgen
    ARGS --opts-file ${QMB_GEN_ROBOTS}/op3_like.qmbgen --axis-tol 0.05)
  qmb_gen_test(NAME test_gen_op3 LIBS qmb_model_op3 qmb_model_op3_approx DEFS QMB_GEN_TEST_OP3
    QMB_GEN_TEST_OP3_PREPARED="${QMB_GENERATED_MODEL_DIR}/qmb_model_op3_prepared.urdf"
    QMB_GEN_TEST_OP3_APPROX_PREPARED="${QMB_GENERATED_MODEL_DIR}/qmb_model_op3_approx_prepared.urdf")
endif()
