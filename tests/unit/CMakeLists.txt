# Check suites, one per library module; run by ctest (label unit).
set(QMB_UNIT_SUITES la quat kin model ukf common constraint project contact step outputs)
foreach(s ${QMB_UNIT_SUITES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${s}.c)
    add_executable(test_${s} test_${s}.c)
    target_link_libraries(test_${s} PRIVATE qmb PkgConfig::CHECK m)
    target_include_directories(test_${s} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
    # test code compares against double references on purpose
    target_compile_options(test_${s} PRIVATE ${QMB_WARNINGS} -Wno-missing-prototypes -Wno-double-promotion)
    add_test(NAME unit_${s} COMMAND test_${s})
    # under an emulator (the Geode build runs them in qemu-i386) ~5x slower
    if(CMAKE_CROSSCOMPILING)
      set_tests_properties(unit_${s} PROPERTIES LABELS unit TIMEOUT 600)
    else()
      set_tests_properties(unit_${s} PROPERTIES LABELS unit TIMEOUT 120)
    endif()
  endif()
endforeach()
