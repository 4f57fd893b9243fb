# One house style: every C file as the repository's .clang-format has it
# (label style).
find_program(QMB_CLANG_FORMAT NAMES clang-format clang-format-14)
if(QMB_CLANG_FORMAT)
  add_test(NAME style_format
    COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${QMB_CLANG_FORMAT} -DROOT=${PROJECT_SOURCE_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_format.cmake)
  set_tests_properties(style_format PROPERTIES LABELS style TIMEOUT 120)
else()
  message(WARNING "clang-format not found: no style_format test (tools/qmb-setup installs it)")
endif()

# Short functions in the library, the host tools and the tests: none over 80
# lines (tools/common/func_lengths.py)
add_test(NAME style_func_lengths
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/common/func_lengths.py
          ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/port
          ${PROJECT_SOURCE_DIR}/tools ${PROJECT_SOURCE_DIR}/tests --over 80)
set_tests_properties(style_func_lengths PROPERTIES LABELS style TIMEOUT 60)
