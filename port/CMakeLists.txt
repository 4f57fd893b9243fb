# qmb_port: the platform layer (monotonic clock, assertion hook).
add_library(qmb_port STATIC qmb_port_posix.c)
add_library(qmb::port ALIAS qmb_port)
target_include_directories(qmb_port PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/qmb>)
target_compile_options(qmb_port PRIVATE ${QMB_WARNINGS})
