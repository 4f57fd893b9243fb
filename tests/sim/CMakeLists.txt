# Simulator tests (label sim): unit tests of the walking / sensor code and
# end-to-end runs of qmb-sim.
add_executable(test_sim_core test_sim_core.c)
target_link_libraries(test_sim_core PRIVATE qmb_simcore qmb_lcm PkgConfig::CHECK)
target_compile_options(test_sim_core PRIVATE ${QMB_WARNINGS})
target_compile_definitions(test_sim_core PRIVATE QMB_TEST_NAO_XML="${QMB_NAO_XML}" _DEFAULT_SOURCE)
add_test(NAME sim_core COMMAND test_sim_core)
set_tests_properties(sim_core PROPERTIES LABELS sim TIMEOUT 60)
