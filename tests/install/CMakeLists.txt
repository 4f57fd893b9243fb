# The README's motion-module example, built against the installed package.
add_test(NAME install_example
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_example.sh
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work
          ${CMAKE_C_COMPILER})
set_tests_properties(install_example PROPERTIES LABELS install TIMEOUT 300)
