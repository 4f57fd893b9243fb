# Host-in-the-loop tests.
#  label integration:
#   hil_eval_synth       the evaluator on a synthetic log with known errors
#   hil_eval_absent      the same log without leg odometry: reported as absent
#   hil_walk             experiment 1 end to end through qmb-hil
#   hil_collision        experiment 2 end to end, checked against the walk run
#  label cli: qmb-eval on damaged logs and bad command lines (hil_eval_<case>)
#  label suite: the short scenario suite (hil_suite_short)
set(QMB_TEST_PYTHON /usr/bin/python3)

add_executable(hil_synth_log hil_synth_log.c)
target_link_libraries(hil_synth_log PRIVATE qmb_lcm qmb_toolcommon m)
target_compile_options(hil_synth_log PRIVATE ${QMB_WARNINGS})

set(_synth ${CMAKE_CURRENT_BINARY_DIR}/synth)
add_test(NAME hil_eval_synth
  COMMAND sh -c "rm -rf '${_synth}' && mkdir -p '${_synth}' && \
'$<TARGET_FILE:hil_synth_log>' '${_synth}/synth.lcmlog' && \
'$<TARGET_FILE:qmb-eval>' --out '${_synth}' '${_synth}/synth.lcmlog' && \
'${QMB_TEST_PYTHON}' '${QMB_HIL_PLOT}' '${_synth}' && \
'${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_eval_synth.py' '${_synth}' --plots")
set_tests_properties(hil_eval_synth PROPERTIES LABELS integration TIMEOUT 60)
set(_absent ${CMAKE_CURRENT_BINARY_DIR}/synth_absent)
add_test(NAME hil_eval_absent
  COMMAND sh -c "rm -rf '${_absent}' && mkdir -p '${_absent}' && \
'$<TARGET_FILE:hil_synth_log>' --filters qmb,ukf '${_absent}/synth.lcmlog' && \
'$<TARGET_FILE:qmb-eval>' --out '${_absent}' '${_absent}/synth.lcmlog' && \
'${QMB_TEST_PYTHON}' '${QMB_HIL_PLOT}' '${_absent}' && \
'${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_eval_synth.py' '${_absent}' --plots \
--absent leg_odometry")
set_tests_properties(hil_eval_absent PROPERTIES LABELS integration TIMEOUT 60)

# qmb-eval on damaged logs and bad command lines (check_eval_damage.py says
# what each case asserts); qmb-eval-asan adds the leak and UB checks (without
# it, -DQMB_ASAN_TESTS=OFF, the plain build runs those cases)
if(TARGET qmb-eval-asan)
  set(_eval_asan $<TARGET_FILE:qmb-eval-asan>)
else()
  set(_eval_asan $<TARGET_FILE:qmb-eval>)
endif()
foreach(_case wild_seq extreme_seq corrupt_header corrupt_magic truncated decode_error
        long_out two_logs bad_options leaks)
  add_test(NAME hil_eval_${_case}
    COMMAND ${QMB_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_eval_damage.py ${_case}
      $<TARGET_FILE:qmb-eval> ${_eval_asan} $<TARGET_FILE:hil_synth_log>
      ${CMAKE_CURRENT_BINARY_DIR}/damage_${_case})
  set_tests_properties(hil_eval_${_case} PROPERTIES LABELS cli TIMEOUT 60)
endforeach()

# ---- host-in-the-loop runs (need the simulator and the estimator node) ------
# qmb-hil's command line: bad values and missing values are usage errors
# (exit 2, at once: a missing value once looped forever)
if(QMB_HIL_RUNNER)
  add_test(NAME hil_runner_options
    COMMAND ${QMB_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_hil_cli.py ${QMB_HIL_RUNNER})
  set_tests_properties(hil_runner_options PROPERTIES LABELS cli TIMEOUT 60)
endif()
if(TARGET qmb-sim AND TARGET qmb-estimator AND QMB_HIL_RUNNER)
  set(_hil ${CMAKE_CURRENT_BINARY_DIR})
  set(QMB_HIL_TEST_SEED 1 CACHE STRING "seed of the host-in-the-loop integration tests")
  set(QMB_HIL_TEST_IMPACT 8 CACHE STRING "impact time (s) of the collision integration test")
  # the filters every run must carry: present, finite, an estimate per sample
  set(QMB_HIL_FILTERS "qmb,leg_odometry,ukf" CACHE STRING
      "filters the host-in-the-loop tests require (comma-separated)")
  # further qmb-sim options for the collision run (a list, e.g. --impact-torque;0)
  set(QMB_HIL_COLLISION_ARGS "" CACHE STRING "extra qmb-sim options of the collision test")
  set(_cargs "")
  foreach(a ${QMB_HIL_COLLISION_ARGS})
    string(APPEND _cargs " --sim-arg '${a}'")
  endforeach()
  set(_check "'${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_hil.py'")
  # limits per filter and metric (check_hil.py --max / --min / --less /
  # --gyro-ratio): the figures of the README (seed 1, measured on this
  # revision) with a margin of 1.5x, rounded up; the claims of the README as
  # comparisons. A run is deterministic for a seed, so a limit fails only
  # when the behaviour changed: update the README's figure with it.
  #   ideal twin walk: QMB 6.5 mm end, 3.6 mm RMS, yaw 0.50 deg, tilt 0.19 deg RMS,
  #   CoM velocity 8.7 mm/s, angular velocity 0.025 rad/s, on the gyro axes
  #   0.97 / 0.93 x the raw gyro (below 1: better than the sensor), NEES
  #   position 0.02 (the frame drift assumes the link-length errors and the
  #   feet's twist a twin does not have), orientation 0.10 (the tilt bias
  #   assumes a real robot's IMU mount and encoders), velocity 0.34 (the
  #   velocity's lag and noise assume a real robot's latencies and joint play;
  #   0.92 without the noise, 2.62 without either), angular velocity 0.54 (its
  #   gyro has no scale error);
  #   leg odometry 14 mm, yaw 0.80 deg, tilt 0.73 deg, 18.6 mm/s; UKF 275 m, tilt 13 deg
#   RMS (its yaw, 149 deg, is not bounded: 1.5x is more than 180 deg)
  set(_walk_limits "--max qmb.com_pos_err_final_m=0.0098 --max qmb.com_pos_err_rms_m=0.0055 --max qmb.yaw_err_final_rad=0.0125 --max qmb.tilt_err_rms_rad=0.0051 --max qmb.com_vel_err_rms_mps=0.0135 --max qmb.ang_vel_err_rms_radps=0.0375 --gyro-ratio qmb=1.0 --max qmb.nees.position.mean=0.027 --max qmb.nees.angular_velocity.mean=0.85 --max qmb.nees.orientation.mean=0.17 --max qmb.nees.velocity.mean=0.54 --min qmb.nees.velocity.mean=0.24 --max leg_odometry.com_pos_err_final_m=0.021 --max leg_odometry.yaw_err_final_rad=0.021 --max leg_odometry.tilt_err_rms_rad=0.019 --max leg_odometry.com_vel_err_rms_mps=0.028 --max ukf.com_pos_err_final_m=420 --max ukf.tilt_err_rms_rad=0.35 --less qmb.com_pos_err_final_m,leg_odometry.com_pos_err_final_m --less qmb.tilt_err_rms_rad,leg_odometry.tilt_err_rms_rad --less qmb.com_vel_err_rms_mps,leg_odometry.com_vel_err_rms_mps --less qmb.com_pos_err_final_m,ukf.com_pos_err_final_m")
  #   ideal twin collision: QMB 52 mm end, tilt 0.32 deg RMS, 12 mm/s;
  #   leg odometry 38 mm, tilt 0.76 deg; UKF 100 m
  set(_coll_limits "--max qmb.com_pos_err_final_m=0.078 --max qmb.tilt_err_rms_rad=0.0091 --max qmb.com_vel_err_rms_mps=0.019 --max leg_odometry.com_pos_err_final_m=0.057 --max leg_odometry.tilt_err_rms_rad=0.0198 --max ukf.com_pos_err_final_m=150 --less qmb.tilt_err_rms_rad,leg_odometry.tilt_err_rms_rad --less qmb.com_vel_err_rms_mps,leg_odometry.com_vel_err_rms_mps")
  #   twin with model mismatch: QMB 32.1 mm end, tilt 1.73 deg RMS, 21.5 mm/s;
  #   leg odometry 30.6 mm and 0.78 deg (ahead of QMB here in both: not claimed
  #   otherwise since the slipped feet's softer rows, 30.5 mm before); UKF 196 m
  set(_mis_limits "--max qmb.com_pos_err_final_m=0.048 --max qmb.tilt_err_rms_rad=0.044 --max qmb.com_vel_err_rms_mps=0.035 --max leg_odometry.com_pos_err_final_m=0.046 --max leg_odometry.tilt_err_rms_rad=0.0206 --max ukf.com_pos_err_final_m=294 --less qmb.com_pos_err_final_m,ukf.com_pos_err_final_m")
  #   realistic walk: QMB 142 mm end, 71 mm RMS, yaw 5.0 deg, tilt 0.67 deg RMS,
  #   21.7 mm/s, 0.113 rad/s, on the gyro axes 0.67 / 0.77 x the raw gyro (the
  #   gyro lead of the simulator's declared 5 ms IMU latency; 1.03 / 1.03 without;
  #   leg odometry 0.71 / 0.83, UKF 0.70 / 0.82, QMB below leg odometry on both axes);
  #   NEES position 3.22 (the frame drift; 36 without it), every step under
  #   chi^2_3(0.95): asserted as the target, 1..6 and 90 %; orientation 1.59
  #   (the tilt bias and the heading's rate; 11.6 without them), every step under
  #   the bound (asserted as the target); velocity 2.06 (the velocity's lag and
  #   noise; 5.15 without the noise, 9.19 without either), 96.8 % of the steps
  #   under the bound (asserted as the target), angular velocity 2.66 (the gyro's scale error and the gyro lead's noise;
  #   8.7 without them), 94 % of the steps under the bound (asserted as the
  #   target);
  #   leg odometry 45 mm (26 mm RMS), yaw 4.2 deg, tilt 1.24 deg, 45 mm/s; UKF 72 m
  #   (the figures named "without" are of the revision that added each term)
  set(_rwalk_limits "--max qmb.com_pos_err_final_m=0.21 --max qmb.com_pos_err_rms_m=0.105 --max qmb.yaw_err_final_rad=0.106 --max qmb.tilt_err_rms_rad=0.0200 --max qmb.com_vel_err_rms_mps=0.0325 --max qmb.ang_vel_err_rms_radps=0.18 --gyro-ratio qmb=0.85 --gyro-ratio leg_odometry=0.9 --gyro-ratio ukf=0.9 --less qmb.ang_vel_err_rms_axes_radps.x,leg_odometry.ang_vel_err_rms_axes_radps.x --less qmb.ang_vel_err_rms_axes_radps.y,leg_odometry.ang_vel_err_rms_axes_radps.y --max leg_odometry.com_pos_err_final_m=0.068 --max leg_odometry.tilt_err_rms_rad=0.0324 --max leg_odometry.com_vel_err_rms_mps=0.068 --max leg_odometry.com_pos_err_rms_m=0.039 --max leg_odometry.yaw_err_final_rad=0.1095 --max ukf.com_pos_err_final_m=108 --max qmb.nees.position.mean=6 --min qmb.nees.position.mean=1 --min qmb.nees.position.share_within_bound=0.9 --max qmb.nees.orientation.mean=6 --min qmb.nees.orientation.mean=1 --min qmb.nees.orientation.share_within_bound=0.9 --max qmb.nees.velocity.mean=6 --min qmb.nees.velocity.mean=1 --min qmb.nees.velocity.share_within_bound=0.9 --max qmb.nees.angular_velocity.mean=6 --min qmb.nees.angular_velocity.mean=1 --min qmb.nees.angular_velocity.share_within_bound=0.9 --less qmb.tilt_err_rms_rad,leg_odometry.tilt_err_rms_rad --less qmb.com_vel_err_rms_mps,leg_odometry.com_vel_err_rms_mps --less qmb.com_pos_err_final_m,ukf.com_pos_err_final_m")
  #   realistic collision: QMB 88 mm end, tilt 0.61 deg RMS, 20 mm/s, on the gyro
  #   axes 0.68 / 0.76 x the raw gyro (leg odometry 0.72 / 0.82);
  #   yaw 3.7 deg; NEES position 2.72, all steps under chi^2_3(0.95) (asserted
  #   as the target), orientation 1.28 (the tilt bias and the heading's rate;
  #   8.6 without them), every step under the bound (asserted as the target);
  #   angular velocity 2.57 (the gyro's scale error and the gyro lead's noise;
  #   8.3 without them), 94 % of the steps under the bound (asserted as the
  #   target); velocity 1.97 (the velocity's lag and noise; 5.17 without the
  #   noise, 9.33 without either), 96.6 % of the steps (asserted as the
  #   target); leg odometry 42 mm, yaw 3.1 deg,
  #   tilt 1.25 deg, 46 mm/s; UKF 82 m
  set(_rcoll_limits "--max qmb.nees.velocity.mean=6 --min qmb.nees.velocity.mean=1 --min qmb.nees.velocity.share_within_bound=0.9 --max qmb.nees.angular_velocity.mean=6 --min qmb.nees.angular_velocity.mean=1 --min qmb.nees.angular_velocity.share_within_bound=0.9 --max qmb.nees.position.mean=6 --min qmb.nees.position.mean=1 --min qmb.nees.position.share_within_bound=0.9 --max qmb.nees.orientation.mean=6 --min qmb.nees.orientation.mean=1 --min qmb.nees.orientation.share_within_bound=0.9 --max qmb.com_pos_err_final_m=0.13 --max qmb.tilt_err_rms_rad=0.0183 --max qmb.com_vel_err_rms_mps=0.030 --gyro-ratio qmb=0.85 --gyro-ratio leg_odometry=0.9 --less qmb.ang_vel_err_rms_axes_radps.x,leg_odometry.ang_vel_err_rms_axes_radps.x --less qmb.ang_vel_err_rms_axes_radps.y,leg_odometry.ang_vel_err_rms_axes_radps.y --max leg_odometry.com_pos_err_final_m=0.064 --max qmb.yaw_err_final_rad=0.0785 --max leg_odometry.yaw_err_final_rad=0.081 --max leg_odometry.tilt_err_rms_rad=0.0328 --max leg_odometry.com_vel_err_rms_mps=0.069 --max ukf.com_pos_err_final_m=122 --less qmb.tilt_err_rms_rad,leg_odometry.tilt_err_rms_rad --less qmb.com_vel_err_rms_mps,leg_odometry.com_vel_err_rms_mps")
  # experiment 1: walk 20 s at 0.07 m/s (these bounds are for the estimator's twin, qmb-sim
  # --profile ideal; the realistic robot is the scenario suite's)
  add_test(NAME hil_walk
    COMMAND sh -c "rm -rf '${_hil}/walk' && '${QMB_HIL_RUNNER}' --experiment walk --out '${_hil}/walk' \
--seed ${QMB_HIL_TEST_SEED} --duration 20 --sim-arg --profile=ideal && \
${_check} walk '${_hil}/walk' --filters ${QMB_HIL_FILTERS} ${_walk_limits}")
  set_tests_properties(hil_walk PROPERTIES LABELS integration TIMEOUT 240
    FIXTURES_SETUP hil_walk_run RUN_SERIAL TRUE)
  # experiment 2: the same walk with the collision; recovery judged against the walk run
  add_test(NAME hil_collision
    COMMAND sh -c "rm -rf '${_hil}/collision' && '${QMB_HIL_RUNNER}' --experiment collision \
--out '${_hil}/collision' --seed ${QMB_HIL_TEST_SEED} --duration 20 --impact-time ${QMB_HIL_TEST_IMPACT} --sim-arg --profile=ideal${_cargs} && \
${_check} collision '${_hil}/collision' --walk '${_hil}/walk' --impact ${QMB_HIL_TEST_IMPACT} \
--filters ${QMB_HIL_FILTERS} ${_coll_limits}")
  set_tests_properties(hil_collision PROPERTIES LABELS integration TIMEOUT 240
    FIXTURES_REQUIRED hil_walk_run RUN_SERIAL TRUE)
  # the estimator not on its own twin: the simulated robot's masses (+-10 %),
  # link lengths (+-2 %) and encoder offsets (5 mrad std) differ from the
  # nominal MJCF the estimator's tables come from; the walk test's bounds
  add_test(NAME hil_walk_mismatch
    COMMAND sh -c "rm -rf '${_hil}/mismatch' && '${QMB_HIL_RUNNER}' --experiment walk --out '${_hil}/mismatch' \
--seed ${QMB_HIL_TEST_SEED} --duration 20 --no-plots --sim-arg --profile=ideal --sim-arg --mismatch-mass --sim-arg 0.1 \
--sim-arg --mismatch-length --sim-arg 0.02 --sim-arg --enc-offset --sim-arg 0.005 && \
${_check} walk '${_hil}/mismatch' --filters ${QMB_HIL_FILTERS} ${_mis_limits}")
  set_tests_properties(hil_walk_mismatch PROPERTIES LABELS integration TIMEOUT 240 RUN_SERIAL TRUE)
  # both experiments on the default, realistic profile (the README's headline)
  add_test(NAME hil_walk_realistic
    COMMAND sh -c "rm -rf '${_hil}/rwalk' && '${QMB_HIL_RUNNER}' --experiment walk --out '${_hil}/rwalk' --seed ${QMB_HIL_TEST_SEED} --duration 20 --no-plots && ${_check} walk '${_hil}/rwalk' --filters ${QMB_HIL_FILTERS} ${_rwalk_limits}")
  set_tests_properties(hil_walk_realistic PROPERTIES LABELS integration TIMEOUT 240
    FIXTURES_SETUP hil_rwalk_run RUN_SERIAL TRUE)
  add_test(NAME hil_collision_realistic
    COMMAND sh -c "rm -rf '${_hil}/rcollision' && '${QMB_HIL_RUNNER}' --experiment collision --out '${_hil}/rcollision' --seed ${QMB_HIL_TEST_SEED} --duration 20 --impact-time ${QMB_HIL_TEST_IMPACT} --no-plots && ${_check} collision '${_hil}/rcollision' --walk '${_hil}/rwalk' --impact ${QMB_HIL_TEST_IMPACT} --filters ${QMB_HIL_FILTERS} ${_rcoll_limits}")
  set_tests_properties(hil_collision_realistic PROPERTIES LABELS integration TIMEOUT 240
    FIXTURES_REQUIRED hil_rwalk_run RUN_SERIAL TRUE)
  # the NAO V5/V6's 3-axis gyro (model set nao_v5) after a 3 s stand, seed 1,
  # realistic profile: the vertical gyro bias learnt standing still and held
  # while walking (README, Choices). Measured: QMB 77.3 mm end, 37.5 mm RMS,
  # yaw 4.34 deg, tilt 0.88 deg RMS, 18.0 mm/s; NEES position 1.65,
  # orientation 2.40, velocity 1.54 (97.7 %), angular velocity 2.49 (95.5 %);
  # leg odometry 46 mm, yaw 0.10 deg, tilt 1.20 deg, 42 mm/s. Without the hold
  # and the standstill (gyro_bias_hold_time = still_rate = 0): 90.6 mm and
  # 5.99 deg, so those two limits are the measured values + 10 % and + 15 %
  # (the others 1.5x, as the tables'); tilt and velocity below leg odometry's
  set(_gyro3_limits "--max qmb.com_pos_err_final_m=0.085 --max qmb.yaw_err_final_rad=0.0871 --max qmb.com_pos_err_rms_m=0.056 --max qmb.tilt_err_rms_rad=0.0229 --max qmb.com_vel_err_rms_mps=0.027 --max qmb.nees.position.mean=6 --min qmb.nees.position.mean=1 --min qmb.nees.position.share_within_bound=0.9 --max qmb.nees.orientation.mean=6 --min qmb.nees.orientation.mean=1 --min qmb.nees.orientation.share_within_bound=0.9 --max qmb.nees.velocity.mean=6 --min qmb.nees.velocity.mean=1 --min qmb.nees.velocity.share_within_bound=0.9 --max qmb.nees.angular_velocity.mean=6 --min qmb.nees.angular_velocity.mean=1 --min qmb.nees.angular_velocity.share_within_bound=0.9 --less qmb.tilt_err_rms_rad,leg_odometry.tilt_err_rms_rad --less qmb.com_vel_err_rms_mps,leg_odometry.com_vel_err_rms_mps")
  add_test(NAME hil_walk_gyro3
    COMMAND sh -c "rm -rf '${_hil}/gyro3' && '${QMB_HIL_RUNNER}' --experiment walk --out '${_hil}/gyro3' --seed ${QMB_HIL_TEST_SEED} --duration 20 --no-plots --sim-arg --gyro-axes --sim-arg 3 --sim-arg --stand-time --sim-arg 3 --est-arg --model --est-arg nao_v5 && ${_check} walk '${_hil}/gyro3' --filters ${QMB_HIL_FILTERS} ${_gyro3_limits}")
  set_tests_properties(hil_walk_gyro3 PROPERTIES LABELS integration TIMEOUT 240 RUN_SERIAL TRUE)
  # the fallback without network namespaces: replay of the simulator's own log
  add_test(NAME hil_replay_fallback
    COMMAND sh -c "rm -rf '${_hil}/replay' && '${QMB_HIL_RUNNER}' --experiment walk --mode replay \
--out '${_hil}/replay' --seed ${QMB_HIL_TEST_SEED} --duration 5 --no-plots >'${_hil}/replay.out' 2>&1; \
rc=$?; cat '${_hil}/replay.out'; test $rc -eq 0 && grep -q 'REPLAY MODE' '${_hil}/replay.out' && \
${_check} walk '${_hil}/replay' --filters ${QMB_HIL_FILTERS}")
  set_tests_properties(hil_replay_fallback PROPERTIES LABELS integration TIMEOUT 120)

  # the short scenario suite (label suite): every scenario ran, every run
  # complete and finite for every filter, the summary written
  set(QMB_HIL_SUITE_SCENARIOS
      "walk,collision,friction_0.4,fsr_offset_2N,hip_play_0.5deg,slope_1deg,mismatch_x2,speed_0.15,walk_40s"
      CACHE STRING
      "scenarios of the short suite that the suite test runs (comma-separated)")
  add_test(NAME hil_suite_short
    COMMAND sh -c "rm -rf '${_hil}/suite_short' && '${QMB_HIL_RUNNER}' --suite short \
--out '${_hil}/suite_short' --scenarios ${QMB_HIL_SUITE_SCENARIOS} && \
'${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_suite.py' '${_hil}/suite_short' \
--scenarios ${QMB_HIL_SUITE_SCENARIOS} --seeds 1 --filters ${QMB_HIL_FILTERS} --max-gyro-ratio qmb=1.0")
  set_tests_properties(hil_suite_short PROPERTIES LABELS suite TIMEOUT 600 RUN_SERIAL TRUE)
  # the README's twelve-seed comparison (five scenarios x seeds 1-12, 60 runs,
  # about 2 min): QMB-UKF ahead of leg odometry in every scenario's mean CoM
  # error (end and RMS), |yaw| at the end, tilt RMS, CoM velocity and angular
  # velocity RMS, and its mean CoM errors within the measured values + 10 %
  # (measured, end / RMS: walk 0.132 / 0.064, collision 0.179 / 0.082,
  # friction 0.295 / 0.143, hip play 0.168 / 0.075, slope 0.118 / 0.057 m);
  # and the torso's NEES means (position / orientation / angular velocity):
  # the walk's within the target's 1..6 (measured 1.77 / 2.59 / 3.46), the
  # collision's within the measured + 10 % (2.77 / 3.11 / 8.59: over in its
  # angular velocity from seed 11, where the robot stumbles after the impact,
  # and seed 6, whose feet twist by 28 deg/m, 2.5 sigma of the heading's rate);
  # the velocity's: the walk's within the target's 1..6 (measured 2.91, 92.3 %
  # of the steps under the bound), the collision's within the measured + 10 %
  # (12.22, 86 %: seed 11's stumble)
  set(_seeds "1,2,3,4,5,6,7,8,9,10,11,12")
  set(_seed_scen "walk,collision,friction_0.4,hip_play_0.5deg,slope_1deg")
  add_test(NAME hil_suite_seeds
    COMMAND sh -c "rm -rf '${_hil}/suite_seeds' && '${QMB_HIL_RUNNER}' --suite full --out '${_hil}/suite_seeds' --scenarios ${_seed_scen} --seeds ${_seeds} --jobs 2 && '${QMB_TEST_PYTHON}' '${CMAKE_CURRENT_SOURCE_DIR}/check_suite.py' '${_hil}/suite_seeds' --scenarios ${_seed_scen} --seeds 12 --filters ${QMB_HIL_FILTERS} --ahead com_pos_err_final_m --ahead com_pos_err_rms_m --ahead tilt_err_rms_rad --ahead yaw_err_final_rad --ahead com_vel_err_rms_mps --ahead ang_vel_err_rms_radps --max-gyro-ratio qmb=1.0 --max-mean walk:qmb.com_pos_err_final_m=0.145 --max-mean collision:qmb.com_pos_err_final_m=0.197 --max-mean friction_0.4:qmb.com_pos_err_final_m=0.325 --max-mean hip_play_0.5deg:qmb.com_pos_err_final_m=0.185 --max-mean slope_1deg:qmb.com_pos_err_final_m=0.130 --max-mean walk:qmb.com_pos_err_rms_m=0.071 --max-mean collision:qmb.com_pos_err_rms_m=0.090 --max-mean friction_0.4:qmb.com_pos_err_rms_m=0.157 --max-mean hip_play_0.5deg:qmb.com_pos_err_rms_m=0.083 --max-mean slope_1deg:qmb.com_pos_err_rms_m=0.063 --max-mean walk:qmb.nees.position.mean=6 --min-mean walk:qmb.nees.position.mean=1 --max-mean walk:qmb.nees.orientation.mean=6 --min-mean walk:qmb.nees.orientation.mean=1 --max-mean walk:qmb.nees.angular_velocity.mean=6 --min-mean walk:qmb.nees.angular_velocity.mean=1 --max-mean collision:qmb.nees.position.mean=3.05 --max-mean collision:qmb.nees.orientation.mean=3.42 --max-mean collision:qmb.nees.angular_velocity.mean=9.45 --max-mean walk:qmb.nees.velocity.mean=6 --min-mean walk:qmb.nees.velocity.mean=1 --max-mean collision:qmb.nees.velocity.mean=13.4")
  set_tests_properties(hil_suite_seeds PROPERTIES LABELS suite TIMEOUT 900 RUN_SERIAL TRUE)
else()
  message(STATUS "hil: qmb-sim or qmb-estimator not built; no host-in-the-loop tests")
endif()

# ---- the estimator node on lost and late samples (replay of a mangled log) ----
if(TARGET qmb-sim AND TARGET qmb-estimator)
  add_executable(hil_log_mangle hil_log_mangle.c)
  target_link_libraries(hil_log_mangle PRIVATE qmb_lcm qmb_toolcommon m)
  target_compile_options(hil_log_mangle PRIVATE ${QMB_WARNINGS})
  set(_g ${CMAKE_CURRENT_BINARY_DIR}/gaps)
  # 5 s = 1000 samples; seq 49, 99, .., 999 dropped (20; the last is no visible gap),
  # seq 18 + 37 k repeated late (27, less seq 499 which is dropped)
  add_test(NAME hil_estimator_gaps
    COMMAND sh -c "rm -rf '${_g}' && mkdir -p '${_g}' && \
'$<TARGET_FILE:qmb-sim>' --scenario walk --duration 5 --seed 3 --lcm-url memq:// --quiet --log '${_g}/sim.lcmlog' && \
'$<TARGET_FILE:hil_log_mangle>' '${_g}/sim.lcmlog' '${_g}/lossy.lcmlog' 50 37 && \
'$<TARGET_FILE:qmb-estimator>' --lcm-url 'file://${_g}/lossy.lcmlog?speed=0' --log '${_g}/run.lcmlog' 2>'${_g}/estimator.log' && \
cat '${_g}/estimator.log' && \
grep -q '980 processed, 19 lost (19 gaps), 26 late' '${_g}/estimator.log' && \
'$<TARGET_FILE:qmb-eval>' --quiet --out '${_g}' '${_g}/run.lcmlog' && \
'${QMB_TEST_PYTHON}' -c \"import json,sys; f=json.load(open('${_g}/report.json'))['filters']; \
print(f['qmb']['steps'], f['ukf']['steps'], f['qmb']['nan_steps']); \
sys.exit(0 if f['qmb']['steps']==980 and f['ukf']['steps']==980 and f['qmb']['nan_steps']==0 and f['ukf']['nan_steps']==0 else 1)\"")
  set_tests_properties(hil_estimator_gaps PROPERTIES LABELS integration TIMEOUT 120)
endif()

# ---- leg odometry (tools/legodo): Check unit suite ----------------------------
if(TARGET qmb_legodo AND TARGET qmb_model_nao)
  add_executable(test_legodo test_legodo.c)
  target_link_libraries(test_legodo PRIVATE qmb_legodo qmb_model_nao qmb_toolcommon PkgConfig::CHECK m)
  target_compile_options(test_legodo PRIVATE ${QMB_WARNINGS})
  add_test(NAME unit_legodo COMMAND test_legodo)
  set_tests_properties(unit_legodo PROPERTIES LABELS unit TIMEOUT 60)
endif()

# ---- the estimator node's sample checks (tools/hil/est_seq.c): Check unit suite ----
add_executable(test_est_seq test_est_seq.c ${PROJECT_SOURCE_DIR}/tools/hil/est_seq.c)
target_include_directories(test_est_seq PRIVATE ${PROJECT_SOURCE_DIR}/tools/hil)
target_link_libraries(test_est_seq PRIVATE PkgConfig::CHECK)
target_compile_options(test_est_seq PRIVATE ${QMB_WARNINGS})
add_test(NAME unit_est_seq COMMAND test_est_seq)
set_tests_properties(unit_est_seq PROPERTIES LABELS unit TIMEOUT 30)

# ---- the estimator node hardened: hostile messages, bad seq/utime, restarts,
# bursts of lost samples, command lines (scripts in this folder) ----------------
if(TARGET qmb-sim AND TARGET qmb-estimator AND TARGET hil_log_mangle)
  add_executable(hil_hostile_log hil_hostile_log.c)
  target_link_libraries(hil_hostile_log PRIVATE qmb_lcm qmb_toolcommon)
  target_compile_options(hil_hostile_log PRIVATE ${QMB_WARNINGS})
  if(TARGET qmb-estimator-asan)
    set(_asan $<TARGET_FILE:qmb-estimator-asan>)
  else()
    set(_asan "")
  endif()
  add_test(NAME hil_estimator_hostile
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/est_hostile.sh $<TARGET_FILE:qmb-sim>
            $<TARGET_FILE:qmb-estimator> "${_asan}" $<TARGET_FILE:hil_hostile_log>
            $<TARGET_FILE:qmb-eval> ${CMAKE_CURRENT_BINARY_DIR}/hostile)
  set_tests_properties(hil_estimator_hostile PROPERTIES LABELS integration TIMEOUT 180)
  add_test(NAME hil_estimator_seq
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/est_seq_cases.sh $<TARGET_FILE:qmb-sim>
            $<TARGET_FILE:qmb-estimator> "${_asan}" $<TARGET_FILE:hil_log_mangle>
            ${CMAKE_CURRENT_BINARY_DIR}/seqcases)
  set_tests_properties(hil_estimator_seq PROPERTIES LABELS integration TIMEOUT 180)
  add_test(NAME hil_estimator_bursts
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/est_bursts.sh $<TARGET_FILE:qmb-sim>
            $<TARGET_FILE:qmb-estimator> $<TARGET_FILE:hil_log_mangle>
            ${CMAKE_CURRENT_BINARY_DIR}/bursts)
  set_tests_properties(hil_estimator_bursts PROPERTIES LABELS integration TIMEOUT 180)
  add_test(NAME hil_estimator_latency
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/est_latency.sh $<TARGET_FILE:qmb-sim>
            $<TARGET_FILE:qmb-estimator> $<TARGET_FILE:hil_log_mangle> $<TARGET_FILE:qmb-eval>
            ${CMAKE_CURRENT_BINARY_DIR}/latency)
  set_tests_properties(hil_estimator_latency PROPERTIES LABELS integration TIMEOUT 180)
endif()
if(TARGET qmb-estimator)
  add_test(NAME cli_estimator
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/est_cli.sh $<TARGET_FILE:qmb-estimator> qmb-estimator)
  set_tests_properties(cli_estimator PROPERTIES LABELS cli TIMEOUT 30)
endif()
