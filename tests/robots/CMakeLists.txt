# The estimator on robots nobody here wrote, in MuJoCo (label robots): the
# tables of tools/gen/robots (MuJoCo's stock humanoid, the OP3-like URDF),
# a scripted motion, sensors synthesised from MuJoCo's state, the estimate
# against MuJoCo's truth. See README.md.
find_package(mujoco REQUIRED)

# qmb_robot_run(NAME robot MODEL file KNEE encoder ARGS bounds...): the host
# program for one table (each table links its own sized library build), the
# test robots_<robot>, and fault-injection tests, each passing only when the
# run fails for the reason named in its regular expression:
#   _gain     every encoder reads 20 % high: root position and CoM
#   _accbias  0.3 m/s^2 on every accelerometer axis: tilt
#   _gyrobias 0.5 rad/s on every gyro axis: yaw (in some phase), and the bias fault flagged
#             (every other run fails on a flagged step)
#   _nofsr    no force on the first sole: contact while loaded
#   _flip     the knee encoder KNEE with the wrong sign: the estimator drops
#             that foot's contact (its kinematics contradict it), CoM
#   _baddt    dt = 0 at step 100: a refused step
function(qmb_robot_run)
  cmake_parse_arguments(R "" "NAME;MODEL;KNEE" "ARGS;BIASED" ${ARGN})
  set(exe qmb-robot-${R_NAME})
  add_executable(${exe} robot_run.c)
  target_compile_options(${exe} PRIVATE ${QMB_WARNINGS})
  target_compile_definitions(${exe} PRIVATE ROBOT=${R_NAME}
    ROBOT_HEADER="qmb_model_${R_NAME}.h" _DEFAULT_SOURCE)
  target_link_libraries(${exe} PRIVATE qmb_model_${R_NAME} qmb_toolcommon mujoco::mujoco m)
  set(run ${exe} --model ${R_MODEL} ${R_ARGS})
  set(t robots_${R_NAME})
  add_test(NAME ${t} COMMAND ${run})
  add_test(NAME ${t}_gain COMMAND ${run} --enc-gain 1.2)
  add_test(NAME ${t}_accbias COMMAND ${run} --acc-bias 0.3)
  add_test(NAME ${t}_gyrobias COMMAND ${run} --gyro-bias 0.5)
  add_test(NAME ${t}_nofsr COMMAND ${run} --fsr-scale 0:0)
  add_test(NAME ${t}_flip COMMAND ${run} --flip-encoder ${R_KNEE})
  add_test(NAME ${t}_baddt COMMAND ${run} --bad-dt-step 100)
  set_tests_properties(${t} ${t}_gain ${t}_accbias ${t}_gyrobias ${t}_nofsr ${t}_flip ${t}_baddt
    PROPERTIES LABELS robots TIMEOUT 60)
  # (a regular expression replaces the exit status: the summary line says why)
  set_tests_properties(${t} PROPERTIES PASS_REGULAR_EXPRESSION "^${R_NAME} ok:")
  set_tests_properties(${t}_gain PROPERTIES
    PASS_REGULAR_EXPRESSION "FAILED.* squat:pos-err=.* squat:com-err=")
  set_tests_properties(${t}_accbias PROPERTIES PASS_REGULAR_EXPRESSION "FAILED.* stand:tilt-err=")
  set_tests_properties(${t}_gyrobias PROPERTIES
    PASS_REGULAR_EXPRESSION "FAILED.*:yaw-err=.* bias-flagged-steps=")
  set_tests_properties(${t}_nofsr PROPERTIES
    PASS_REGULAR_EXPRESSION "FAILED.* loaded-without-contact-steps=")
  set_tests_properties(${t}_flip PROPERTIES
    PASS_REGULAR_EXPRESSION "FAILED.* squat:com-err=.* loaded-without-contact-steps=")
  set_tests_properties(${t}_baddt PROPERTIES
    PASS_REGULAR_EXPRESSION "FAILED.* refused-steps=1[(]first 100[)]")
  # the same 0.5 rad/s gyro bias within BIASED (bounds 1.5x the measured
  # errors; README.md): the rejected gyro fails the run on its fault flag alone
  if(R_BIASED)
    add_test(NAME ${t}_gyrobias_bounded COMMAND ${exe} --model ${R_MODEL} ${R_BIASED} --gyro-bias 0.5)
    set_tests_properties(${t}_gyrobias_bounded PROPERTIES LABELS robots TIMEOUT 60
      PASS_REGULAR_EXPRESSION "kg: bias-flagged-steps=[0-9]+\n")
  endif()
endfunction()

# bounds: the measured maxima (README.md) with a margin of about 2x; the
# humanoid stops before the step (it falls after lifting a foot)
if(TARGET qmb_model_humanoid)
  qmb_robot_run(NAME humanoid MODEL ${QMB_MUJOCO_MODELS}/humanoid/humanoid.xml KNEE 6
    ARGS --duration 7 --max-pos-err 0.008 --max-tilt-err 0.5 --max-yaw-err 0.3
         --max-com-err 0.006
    BIASED --duration 7 --max-pos-err 0.07 --max-tilt-err 4.2 --max-yaw-err 3.3
         --max-com-err 0.045)
endif()
if(TARGET qmb_model_op3)
  qmb_robot_run(NAME op3 MODEL ${QMB_GENERATED_MODEL_DIR}/qmb_model_op3_prepared.urdf KNEE 8
    ARGS --max-pos-err 0.006 --single-pos-err 0.007 --max-tilt-err 0.5 --max-yaw-err 1.0
         --max-com-err 0.007
    BIASED --max-pos-err 0.023 --single-pos-err 0.026 --max-tilt-err 3.3 --max-yaw-err 3.6
         --max-com-err 0.025)
  # the step: a left sole that reads 5 N more than it carries keeps its
  # contact in the air (until the estimator sees the kinematics contradict it)
  add_test(NAME robots_op3_fsroffset COMMAND qmb-robot-op3
    --model ${QMB_GENERATED_MODEL_DIR}/qmb_model_op3_prepared.urdf --fsr-offset 0:5)
  set_tests_properties(robots_op3_fsroffset PROPERTIES LABELS robots TIMEOUT 60
    PASS_REGULAR_EXPRESSION "FAILED.* contact-in-the-air-steps=")
endif()
