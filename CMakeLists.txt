cmake_minimum_required(VERSION 3.16)
project(qmb VERSION 0.1.0 LANGUAGES C)

# --- options ---------------------------------------------------------------
option(QMB_FLOAT "qmb_real is float instead of double" OFF)
option(QMB_BUILD_TESTS "build the Check unit tests" ON)
option(QMB_BUILD_TOOLS "build the host tools (MuJoCo simulator, LCM, generator)" ON)
option(QMB_ASSERTS "enable the library's debug assertions (port/ hook)" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "build type" FORCE)
endif()

# warnings are errors everywhere
set(QMB_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wvla -Wshadow
    -Wstrict-prototypes -Wmissing-prototypes -Wdouble-promotion -Wformat=2)

include(GNUInstallDirs)
enable_testing()

# --- the library (src/, include/, port/) -------------------------------------
add_subdirectory(src)
add_subdirectory(port)

# --- host tools, messages, models -------------------------------------------
if(QMB_BUILD_TOOLS)
  add_subdirectory(lcm_types)
  add_subdirectory(tools)
endif()

# --- tests -------------------------------------------------------------------
if(QMB_BUILD_TESTS)
  add_subdirectory(tests)
endif()
