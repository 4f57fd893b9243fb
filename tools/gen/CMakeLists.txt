# qmb-gen: MJCF or URDF (read through MuJoCo) -> qmb_model C table. See README.md.
find_package(mujoco REQUIRED)
find_package(LibXml2 REQUIRED)

add_executable(qmb-gen
  qmb_gen.c    # main: the stages in order
  gen_args.c   # command line, options files
  gen_load.c   # reading the model; URDF preparation
  gen_list.c   # --list
  gen_map.c    # MuJoCo model -> bodies, folded frames, kinematic links, options
  gen_sites.c  # the IMU and the contacts: sites, their sensors
  gen_joint.c  # one joint: hinge axes, common point, offsets
  gen_check.c  # self-check against MuJoCo
  gen_write.c  # the table, its header, the capacities header
  gen_util.c)  # small maths, names, notes
target_compile_options(qmb-gen PRIVATE ${QMB_WARNINGS})
# qmb: only for qmb_default_options() and the public headers; the generator
# never builds a qmb_model of its own, so its capacities do not matter
target_link_libraries(qmb-gen PRIVATE qmb qmb_toolcommon mujoco::mujoco LibXml2::LibXml2 m)

# qmb_generate_model(NAME <name> MODEL <file> [DEPENDS files...] ARGS <qmb-gen options...>)
# writes ${QMB_GENERATED_MODEL_DIR}/qmb_model_<name>.{c,h} and qmb_config_<name>.h
# at build time and sets qmb_model_<name>_SOURCES (the .c and .h) and
# qmb_model_<name>_CONFIG (the capacities header) in the caller's scope; for a
# URDF also qmb_model_<name>_prepared.urdf (what MuJoCo loaded: a simulator
# loads the same model from it) and qmb_model_<name>_PREPARED.
# (MJCF is accepted for MODEL, the old keyword.)
set(QMB_GENERATED_MODEL_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated CACHE INTERNAL
    "directory of the generated qmb_model_*.c/.h tables (need only the qmb headers)")
file(MAKE_DIRECTORY ${QMB_GENERATED_MODEL_DIR})

function(qmb_generate_model)
  cmake_parse_arguments(G "" "NAME;MODEL;MJCF" "DEPENDS;ARGS" ${ARGN})
  if(NOT G_MODEL)
    set(G_MODEL ${G_MJCF})
  endif()
  set(c ${QMB_GENERATED_MODEL_DIR}/qmb_model_${G_NAME}.c)
  set(h ${QMB_GENERATED_MODEL_DIR}/qmb_model_${G_NAME}.h)
  set(cfg ${QMB_GENERATED_MODEL_DIR}/qmb_config_${G_NAME}.h)
  set(prepared)
  set(prepared_args)
  if(G_MODEL MATCHES "\\.urdf$")
    set(prepared ${QMB_GENERATED_MODEL_DIR}/qmb_model_${G_NAME}_prepared.urdf)
    set(prepared_args --save-prepared ${prepared})
  endif()
  add_custom_command(
    OUTPUT ${c} ${h} ${cfg} ${prepared}
    COMMAND qmb-gen --name ${G_NAME} ${G_ARGS} ${prepared_args}
            --out-dir ${QMB_GENERATED_MODEL_DIR} ${G_MODEL}
    DEPENDS qmb-gen ${G_MODEL} ${G_DEPENDS}
    COMMENT "qmb-gen: ${G_MODEL} -> qmb_model_${G_NAME}.c"
    VERBATIM)
  set(qmb_model_${G_NAME}_SOURCES ${c} ${h} PARENT_SCOPE)
  set(qmb_model_${G_NAME}_CONFIG ${cfg} PARENT_SCOPE)
  set(qmb_model_${G_NAME}_PREPARED ${prepared} PARENT_SCOPE)
endfunction()

# qmb_add_robot(NAME <name> MODEL <file.xml|file.urdf> [DEPENDS files...]
#               [LIBRARY <qmb library target>] ARGS <qmb-gen options...>)
# One call from a model to a linkable table:
#   qmb_model_<name>            static library with the table (and its header),
#                               linked PUBLIC to the qmb build it needs;
#   qmb_<name>                  that build: the library sized by the generated
#                               qmb_config_<name>.h (unless LIBRARY names an
#                               existing build, e.g. qmb);
#   qmb_model_<name>_generated  custom target that writes the files.
function(qmb_add_robot)
  cmake_parse_arguments(R "" "NAME;MODEL;LIBRARY" "DEPENDS;ARGS" ${ARGN})
  qmb_generate_model(NAME ${R_NAME} MODEL ${R_MODEL} DEPENDS ${R_DEPENDS} ARGS ${R_ARGS})
  set(srcs ${qmb_model_${R_NAME}_SOURCES})
  set(cfg ${qmb_model_${R_NAME}_CONFIG})
  add_custom_target(qmb_model_${R_NAME}_generated DEPENDS ${srcs} ${cfg})
  set(qmb_model_${R_NAME}_SOURCES ${srcs} PARENT_SCOPE)
  set(qmb_model_${R_NAME}_CONFIG ${cfg} PARENT_SCOPE)
  set(qmb_model_${R_NAME}_PREPARED ${qmb_model_${R_NAME}_PREPARED} PARENT_SCOPE)
  if(R_LIBRARY)
    set(lib ${R_LIBRARY})
  else()
    set(lib qmb_${R_NAME})
    qmb_add_library_sized(${lib} CONFIG_FILE ${cfg} DEPENDS qmb_model_${R_NAME}_generated)
  endif()
  add_library(qmb_model_${R_NAME} STATIC ${srcs})
  target_include_directories(qmb_model_${R_NAME} PUBLIC ${QMB_GENERATED_MODEL_DIR})
  target_compile_options(qmb_model_${R_NAME} PRIVATE ${QMB_WARNINGS})
  target_link_libraries(qmb_model_${R_NAME} PUBLIC ${lib})
  add_dependencies(qmb_model_${R_NAME} qmb_model_${R_NAME}_generated)
endfunction()

# --- the NAO tables, from the same MJCF the simulator loads ----------------
if(NOT DEFINED QMB_NAO_XML)
  set(QMB_NAO_XML ${PROJECT_SOURCE_DIR}/tools/models/nao.xml)
endif()
if(EXISTS ${QMB_NAO_XML})
  file(GLOB qmb_nao_model_files ${PROJECT_SOURCE_DIR}/tools/models/*.xml)
  set(legs LThigh,LTibia,l_ankle,RThigh,RTibia,r_ankle)

  # default: torso + per leg thigh, tibia, foot (7 bodies, 6 joints); head
  # and arms are kinematic links of the torso
  # Touchdown at 4 N, lift-off at 2 N of the 4 summed force sensors (noise
  # 0.3 N each): anchoring earlier and releasing later halved the walk's CoM
  # error at 20 s against 8 N / 4 N (12 mm -> 7 mm, seed 1).
  # The MJCF's gyro has three axes; the NAO V3/V4's has x and y.
  set(nao_sensors --gyro-axes xy --contact-on 0.08 --contact-off 0.04)
  qmb_generate_model(NAME nao MODEL ${QMB_NAO_XML} DEPENDS ${qmb_nao_model_files}
    ARGS --bodies torso,${legs} ${nao_sensors})
  # the paper's "classic UKF": one body (torso), IMU only, CoM from kinematics
  qmb_generate_model(NAME nao_baseline MODEL ${QMB_NAO_XML} DEPENDS ${qmb_nao_model_files}
    ARGS --bodies torso --no-contacts --gyro-axes xy)
  # full body: torso, head, upper arms, forearms, legs (12 bodies)
  qmb_generate_model(NAME nao_full MODEL ${QMB_NAO_XML} DEPENDS ${qmb_nao_model_files}
    ARGS --bodies torso,Head,LBicep,LForeArm,RBicep,RForeArm,${legs} ${nao_sensors})
  # the default bodies with the NAO V5/V6's 3-axis gyro (the estimator's model
  # set nao_v5; the test hil_walk_gyro3)
  qmb_generate_model(NAME nao_v5 MODEL ${QMB_NAO_XML} DEPENDS ${qmb_nao_model_files}
    ARGS --bodies torso,${legs} --gyro-axes xyz --contact-on 0.08 --contact-off 0.04)

  add_library(qmb_model_nao STATIC ${qmb_model_nao_SOURCES} ${qmb_model_nao_baseline_SOURCES})
  target_include_directories(qmb_model_nao PUBLIC ${QMB_GENERATED_MODEL_DIR})
  target_compile_options(qmb_model_nao PRIVATE ${QMB_WARNINGS})
  target_link_libraries(qmb_model_nao PUBLIC qmb)

  add_library(qmb_model_nao_full STATIC ${qmb_model_nao_full_SOURCES})
  target_include_directories(qmb_model_nao_full PUBLIC ${QMB_GENERATED_MODEL_DIR})
  target_compile_options(qmb_model_nao_full PRIVATE ${QMB_WARNINGS})
  target_link_libraries(qmb_model_nao_full PUBLIC qmb_full)

  # for builds without MuJoCo (the 32-bit Geode cross build): the generated
  # sources, and a target that makes them
  set(QMB_GENERATED_MODEL_SOURCES_NAO
      ${QMB_GENERATED_MODEL_DIR}/qmb_model_nao.c ${QMB_GENERATED_MODEL_DIR}/qmb_model_nao_baseline.c
      CACHE INTERNAL "generated NAO model tables for the default qmb build")
  set(QMB_GENERATED_MODEL_SOURCES_NAO_FULL ${QMB_GENERATED_MODEL_DIR}/qmb_model_nao_full.c
      CACHE INTERNAL "generated full-body NAO model table (qmb_full capacities)")
  set(QMB_GENERATED_MODEL_SOURCES_NAO_V5 ${QMB_GENERATED_MODEL_DIR}/qmb_model_nao_v5.c
      CACHE INTERNAL "generated NAO V5/V6 model table (3-axis gyro; the estimator node's)")
  add_custom_target(qmb_models_generated DEPENDS
    ${qmb_model_nao_SOURCES} ${qmb_model_nao_baseline_SOURCES} ${qmb_model_nao_full_SOURCES}
    ${qmb_model_nao_v5_SOURCES})
  # one owner of the custom commands: the libraries wait for it, so a
  # parallel build never runs the same generation twice at once
  add_dependencies(qmb_model_nao qmb_models_generated)
  add_dependencies(qmb_model_nao_full qmb_models_generated)
else()
  message(STATUS "qmb-gen: ${QMB_NAO_XML} not found: no NAO model tables")
endif()

# --- other robots (README.md): each one qmb_add_robot call ------------------
set(QMB_GEN_ROBOTS ${CMAKE_CURRENT_SOURCE_DIR}/robots CACHE INTERNAL "")
# MuJoCo's stock humanoid (Debian package libmujoco-samples)
set(QMB_MUJOCO_MODELS /usr/share/mujoco/model CACHE PATH "MuJoCo's sample models")
if(EXISTS ${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml)
  qmb_add_robot(NAME humanoid MODEL ${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml
    DEPENDS ${QMB_GEN_ROBOTS}/humanoid.qmbgen
    ARGS --opts-file ${QMB_GEN_ROBOTS}/humanoid.qmbgen)
else()
  message(STATUS "qmb-gen: no ${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml (libmujoco-samples): "
                 "no humanoid table")
endif()
# an OP3-like URDF: single-axis servos with offsets between their axes
qmb_add_robot(NAME op3 MODEL ${QMB_GEN_ROBOTS}/op3_like.urdf
  DEPENDS ${QMB_GEN_ROBOTS}/op3_like.qmbgen
  ARGS --opts-file ${QMB_GEN_ROBOTS}/op3_like.qmbgen)
