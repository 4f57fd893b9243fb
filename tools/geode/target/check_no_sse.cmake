# check_no_sse.cmake - fail if any file in FILES (objects or archives) holds
# an SSE instruction: an XMM/YMM/ZMM register, MXCSR access, or an SSE-only
# mnemonic. (The Geode has MMX and the MMX-register subset of SSE, which use
# %mm registers and are allowed.)
#   cmake -DOBJDUMP=objdump -DFILES="a.a;b.a" -P check_no_sse.cmake
set(bad "%[xyz]mm[0-9]|mxcsr|\t(cvt[a-z0-9]+|u?comis[sd]|[lms]fence|fisttp[a-z]*|movnti|popcnt|lddqu)[ \n]")
foreach(f ${FILES})
  execute_process(COMMAND ${OBJDUMP} -d --no-show-raw-insn ${f}
                  OUTPUT_VARIABLE dis RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "objdump failed on ${f}")
  endif()
  string(REGEX MATCHALL "[^\n]*(${bad})[^\n]*" hits "${dis}")
  list(LENGTH hits n)
  string(REGEX MATCHALL "\n +[0-9a-f]+:\t" insns "${dis}")
  list(LENGTH insns ni)
  if(n GREATER 0)
    list(SUBLIST hits 0 10 first)
    string(REPLACE ";" "\n" first "${first}")
    message(FATAL_ERROR "${f}: ${n} SSE instructions, e.g.\n${first}")
  endif()
  if(ni EQUAL 0)
    message(FATAL_ERROR "${f}: no instructions disassembled")
  endif()
  message(STATUS "${f}: ${ni} instructions, no SSE")
endforeach()
