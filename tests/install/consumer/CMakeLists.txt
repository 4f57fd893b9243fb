# A motion module that uses the installed qmb package.
cmake_minimum_required(VERSION 3.16)
project(motion_module C)
find_package(qmb REQUIRED)
add_executable(motion_module motion_module.c)
target_compile_options(motion_module PRIVATE -Wall -Wextra -Wpedantic -Werror -Wvla)
target_link_libraries(motion_module PRIVATE qmb::model_nao qmb::qmb)
