# Tests: Check unit suites (one per library module), then the tool tests.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)

add_subdirectory(unit)
if(QMB_BUILD_TOOLS)
  foreach(t install sim gen hil budget)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}/CMakeLists.txt)
      add_subdirectory(${t})
    endif()
  endforeach()
endif()
