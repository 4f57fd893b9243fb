# qmb-sim: MuJoCo host simulator of the NAO (publishes sensors and truth over LCM).
find_package(mujoco REQUIRED)

# walking, sensor models, robot conventions: a library so the tests can use them
add_library(qmb_simcore STATIC sim_rng.c sim_preview.c sim_walk.c sim_sensors.c sim_robot.c)
target_include_directories(qmb_simcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qmb_simcore PUBLIC mujoco::mujoco m)
target_compile_options(qmb_simcore PRIVATE ${QMB_WARNINGS})

add_executable(qmb-sim qmb_sim.c)
target_link_libraries(qmb-sim PRIVATE qmb_simcore qmb_lcm)
target_compile_options(qmb-sim PRIVATE ${QMB_WARNINGS})
target_compile_definitions(qmb-sim PRIVATE QMB_SIM_DEFAULT_MODEL="${QMB_NAO_XML}")
