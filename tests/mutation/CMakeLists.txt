# Mutation testing (README.md in this folder).
#  label integration: replays of recorded simulator runs through the estimator
#    node with the README's figures as bounds (replay_targets.py); fast (a few
#    seconds each), and the end-to-end stage of the mutation runs
#   mutation_walk_targets       20 s walk on the twin (--profile=ideal, seed 1)
#   mutation_collision_targets  the same walk with the 8 s collision
#   mutation_fall_targets       realistic profile at 0.15 m/s, seed 3: the robot falls
#  label mutation:
#   mutation_list               every mutation's snippet still occurs once in src/
#   mutation_short              the short list of mutants, every one must be killed
#                               (run_mutations.py --list short; scratch build in
#                               build/mutation)
set(QMB_TEST_PYTHON /usr/bin/python3)
set(_mut ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME mutation_list COMMAND ${QMB_TEST_PYTHON} ${_mut}/run_mutations.py --check)
set_tests_properties(mutation_list PROPERTIES LABELS mutation TIMEOUT 30)

add_test(NAME mutation_short
  COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS
          ${QMB_TEST_PYTHON} ${_mut}/run_mutations.py --list short --jobs 2
          --work ${CMAKE_BINARY_DIR}/mutation)
set_tests_properties(mutation_short PROPERTIES LABELS mutation TIMEOUT 900 RUN_SERIAL TRUE)

if(TARGET qmb-sim AND TARGET qmb-estimator AND TARGET qmb-eval)
  set(_rt ${QMB_TEST_PYTHON} ${_mut}/replay_targets.py --sim $<TARGET_FILE:qmb-sim>
      --est $<TARGET_FILE:qmb-estimator> --eval $<TARGET_FILE:qmb-eval>)
  # measured (this main): CoM 5.6 mm final, 3.2 mm RMS; yaw 0.0082 rad; tilt RMS
  # 0.0034 rad; CoM velocity RMS 0.009 m/s; angular velocity RMS x, y 0.0085,
  # all axes 0.025 rad/s; NEES within the 95 % bound: position, orientation and
  # angular velocity 100 %, velocity 94 %. Bounds: the README's targets (2 cm,
  # 1 degree of yaw), about 3x the measured figures for the rest.
  add_test(NAME mutation_walk_targets
    COMMAND ${_rt} --work ${CMAKE_CURRENT_BINARY_DIR}/walk
      --sim-args "--scenario walk --duration 20 --seed 1 --profile=ideal"
      --max qmb.com_pos_err_final_m=0.02 --max qmb.com_pos_err_rms_m=0.01
      --max qmb.yaw_err_final_rad=0.01745 --max qmb.tilt_err_rms_rad=0.01
      --max qmb.com_vel_err_rms_mps=0.03 --max qmb.ang_vel_err_rms_radps=0.06
      --max qmb.ang_vel_err_rms_axes_radps.x=0.025 --max qmb.ang_vel_err_rms_axes_radps.y=0.025
      --min qmb.nees.position.share_within_bound=0.9
      --min qmb.nees.orientation.share_within_bound=0.9
      --min qmb.nees.velocity.share_within_bound=0.8
      --min qmb.nees.angular_velocity.share_within_bound=0.9)
  set_tests_properties(mutation_walk_targets PROPERTIES LABELS integration TIMEOUT 120)
  # measured: CoM 4.7 cm final; yaw 0.037 rad; tilt RMS 0.0057 rad; CoM velocity
  # RMS 0.012 m/s; angular velocity RMS x, y 0.010 rad/s
  add_test(NAME mutation_collision_targets
    COMMAND ${_rt} --work ${CMAKE_CURRENT_BINARY_DIR}/collision --experiment collision
      --sim-args "--scenario collision --duration 20 --seed 1 --impact-time 8 --profile=ideal"
      --max qmb.com_pos_err_final_m=0.10 --max qmb.yaw_err_final_rad=0.09
      --max qmb.tilt_err_rms_rad=0.015 --max qmb.com_vel_err_rms_mps=0.03
      --max qmb.ang_vel_err_rms_axes_radps.x=0.025 --max qmb.ang_vel_err_rms_axes_radps.y=0.025)
  set_tests_properties(mutation_collision_targets PROPERTIES LABELS integration TIMEOUT 120)
  # measured: CoM 1.05 m final, 1.08 m at most (44 m before the no-support
  # pseudo measurements); CoM velocity RMS 0.32 m/s. Lying on the floor the
  # error wanders between 0.3 and 1.1 m (0.23 m at the end with the simulator's
  # accelerometer before it read the realised accelerations: the same run to
  # 17 s), so the end bound is 1.5 m
  add_test(NAME mutation_fall_targets
    COMMAND ${_rt} --work ${CMAKE_CURRENT_BINARY_DIR}/fall
      --sim-args "--scenario walk --duration 20 --seed 3 --speed 0.15"
      --max qmb.com_pos_err_final_m=1.5 --max qmb.com_pos_err_max_m=2.0
      --max qmb.com_vel_err_rms_mps=1.0)
  set_tests_properties(mutation_fall_targets PROPERTIES LABELS integration TIMEOUT 120)
endif()
