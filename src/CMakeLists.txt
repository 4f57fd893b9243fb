# libqmb: the estimator. Depends on libc and libm only.
set(QMB_SOURCES
  qmb_la.c           # small dense linear algebra, Cholesky
  qmb_quat.c         # quaternions and SO(3) maps
  qmb_model.c        # model check, default options, status strings
  qmb_kin.c          # forward kinematics, kinematic links, centre of mass
  qmb_ukf.c          # per-body quaternion UKF (paper eq. 2)
  qmb_common.c       # the common mode: its state, anchors, floor rule, hygiene
  qmb_common_kf.c    # its Kalman filter: the root's prediction, measurement updates
  qmb_constraint.c   # joint / contact constraint rows and Jacobians
  qmb_project.c      # covariance-weighted projection (paper sec. 6): the iteration
  qmb_project_sys.c  # its linear system: assembly, factor, solve
  qmb_project_cov.c  # its covariance updates
  qmb_project_drop.c # slips: the slip test, a contact's rows out of the system
  qmb_contact.c      # stance detection and anchors
  qmb_step.c         # the step pipeline, reset, accessors
)
list(TRANSFORM QMB_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
# the sources, for library builds defined in other directories
set_property(GLOBAL PROPERTY QMB_LIBRARY_SOURCES ${QMB_SOURCES})

# qmb_add_library(NAME [capacity definitions...]): one build of the library
# with its own capacities (PUBLIC, so every user sees the same values).
function(qmb_add_library name)
  get_property(sources GLOBAL PROPERTY QMB_LIBRARY_SOURCES)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name}
    PUBLIC  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/port)
  target_compile_options(${name} PRIVATE ${QMB_WARNINGS} -fno-common -fstack-usage)
  target_compile_definitions(${name} PUBLIC ${ARGN})
  if(QMB_FLOAT)
    target_compile_definitions(${name} PUBLIC QMB_USE_FLOAT)
  endif()
  if(QMB_ASSERTS)
    target_compile_definitions(${name} PRIVATE QMB_ENABLE_ASSERT)
    target_link_libraries(${name} PUBLIC qmb_port)
  endif()
  target_link_libraries(${name} PUBLIC m)
endfunction()

# qmb_add_library_sized(NAME CONFIG_FILE header [DEPENDS targets...]): a build
# of the library sized by a capacities header (e.g. qmb_config_<model>.h that
# qmb-gen writes for its table): QMB_CONFIG_FILE points at it for the library
# and, PUBLIC, for every user. DEPENDS: the targets that make the header.
function(qmb_add_library_sized name)
  cmake_parse_arguments(L "" "CONFIG_FILE" "DEPENDS" ${ARGN})
  if(NOT L_CONFIG_FILE)
    message(FATAL_ERROR "qmb_add_library_sized(${name}): CONFIG_FILE is required")
  endif()
  qmb_add_library(${name} "QMB_CONFIG_FILE=\"${L_CONFIG_FILE}\"")
  if(L_DEPENDS)
    add_dependencies(${name} ${L_DEPENDS})
  endif()
endfunction()

# the default build: sized for the default NAO model (torso + legs)
qmb_add_library(qmb)
add_library(qmb::qmb ALIAS qmb)
# the full-body build: 12 bodies (torso, head, arms, legs), 78 rows
qmb_add_library(qmb_full QMB_MAX_BODIES=12 QMB_MAX_JOINTS=12 QMB_MAX_ROWS=80)
