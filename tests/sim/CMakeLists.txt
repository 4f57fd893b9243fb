# Simulator tests (label sim): unit tests of the walking / sensor code and
# end-to-end runs of qmb-sim.
add_executable(test_sim_core test_sim_core.c)
target_link_libraries(test_sim_core PRIVATE qmb_simcore qmb_lcm PkgConfig::CHECK)
target_compile_options(test_sim_core PRIVATE ${QMB_WARNINGS})
target_compile_definitions(test_sim_core PRIVATE QMB_TEST_NAO_XML="${QMB_NAO_XML}" _DEFAULT_SOURCE)
add_test(NAME sim_core COMMAND test_sim_core)
set_tests_properties(sim_core PROPERTIES LABELS sim TIMEOUT 60)

add_executable(test_sim_run test_sim_run.c)
target_include_directories(test_sim_run PRIVATE ${PROJECT_SOURCE_DIR}/tools/sim ${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim)
target_link_libraries(test_sim_run PRIVATE qmb_lcm PkgConfig::CHECK m)
target_compile_options(test_sim_run PRIVATE ${QMB_WARNINGS})
add_test(NAME sim_run COMMAND test_sim_run $<TARGET_FILE:qmb-sim>)
set_tests_properties(sim_run PROPERTIES LABELS sim TIMEOUT 120)

# lock-step over UDP multicast inside a private network namespace (skipped
# where unshare -n is not allowed)
find_program(QMB_UNSHARE unshare)
find_program(QMB_IP ip PATHS /usr/sbin /sbin)
add_executable(test_sim_lockstep test_sim_lockstep.c)
target_link_libraries(test_sim_lockstep PRIVATE qmb_lcm)
target_compile_options(test_sim_lockstep PRIVATE ${QMB_WARNINGS})
if(QMB_UNSHARE AND QMB_IP)
  add_test(NAME sim_lockstep
    COMMAND sh -c "'${QMB_UNSHARE}' -n true 2>/dev/null || exit 77; exec '${QMB_UNSHARE}' -n sh -c \"'${QMB_IP}' link set lo up && '${QMB_IP}' route add 224.0.0.0/4 dev lo && exec '$<TARGET_FILE:test_sim_lockstep>' '$<TARGET_FILE:qmb-sim>'\"")
  set_tests_properties(sim_lockstep PROPERTIES LABELS sim TIMEOUT 60 SKIP_RETURN_CODE 77)
endif()
