# toolchain-geode.cmake - build qmb for the NAO V3 computer: AMD Geode LX 800
# (i586 + cmov/MMX/3DNow!, x87 FPU only, no SSE).
#
#   cmake -S . -B build-geode -DCMAKE_TOOLCHAIN_FILE=port/toolchain-geode.cmake
#   cmake --build build-geode && ctest --test-dir build-geode
#
# The host's multilib gcc builds 32-bit code (packages gcc-multilib,
# libc6-dev-i386, and check:i386 + libsubunit-dev:i386 for the unit tests).
# Tests run under user-mode QEMU emulating a CPU without SSE (pentium2): an
# SSE instruction anywhere in a test program, libc included, traps with
# SIGILL. Host tools (MuJoCo, LCM) are not built for the target.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR i586)

# The target flags are part of the compiler command (CMAKE_C_COMPILER may be a
# list: compiler, then mandatory arguments), so a CMAKE_C_FLAGS given on the
# command line cannot drop them. QMB_GEODE_CC picks another gcc.
if(NOT QMB_GEODE_CC)
  set(QMB_GEODE_CC gcc)
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES QMB_GEODE_CC)
# -fexcess-precision=fast: intermediate results stay in the x87 registers
# (80 bits: more precise than the double they would be rounded to, never
# less) instead of a store and reload at every assignment, which C11's
# standard mode would force in every accumulation loop; -fno-math-errno:
# sqrt is the one fsqrt instruction (the library never reads errno).
set(CMAKE_C_COMPILER ${QMB_GEODE_CC} -m32 -march=geode -mtune=geode -mfpmath=387 -mno-sse -mno-sse2
    -fno-pie -fexcess-precision=fast -fno-math-errno)
# -O3 for the target (the default build type is RelWithDebInfo, -O2): on the
# Geode estimate of the realistic 2.5 s walk the worst step 6.59 ms instead
# of 7.07, the recorded walk's 4.57 instead of 4.93 (-funroll-loops on top:
# 1 % more, not taken)
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG" CACHE STRING "flags of the RelWithDebInfo build")
# non-PIE: position-independent i386 code would spend %ebx on the GOT
set(CMAKE_EXE_LINKER_FLAGS_INIT "-m32 -no-pie")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-m32")
set(CMAKE_MODULE_LINKER_FLAGS_INIT "-m32")

# 32-bit libraries and pkg-config files of the i386 multiarch packages
set(CMAKE_LIBRARY_ARCHITECTURE i386-linux-gnu)
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/i386-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# run target programs (ctest, try_run) under QEMU; pentium2 has MMX but no SSE
find_program(QMB_QEMU_I386 qemu-i386)
if(QMB_QEMU_I386)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${QMB_QEMU_I386};-cpu;pentium2;-L;/")
endif()

# the host tools need MuJoCo and LCM for the host; not part of a target build
set(QMB_BUILD_TOOLS OFF CACHE BOOL "host tools are not built for the Geode" FORCE)
set(QMB_GEODE ON CACHE INTERNAL "the Geode cross build")
