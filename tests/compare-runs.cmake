# Passes when WITH/summary.json has max_torque_step at least RATIO times
# smaller than WITHOUT/summary.json, and WITH has no non-optimal tick and,
# when COUNTED, zero allocations per tick.
file(READ ${WITH}/summary.json a)
file(READ ${WITHOUT}/summary.json b)
string(JSON sa GET "${a}" max_torque_step)
string(JSON sb GET "${b}" max_torque_step)
string(JSON alloc GET "${a}" heap_allocations_per_tick)
string(JSON bad GET "${a}" non_optimal_ticks)
math(EXPR dummy "0")
# Counted only where the tool links the allocation counter (not under sanitizers).
if(COUNTED AND NOT alloc EQUAL 0)
  message(FATAL_ERROR "heap_allocations_per_tick = ${alloc}")
endif()
if(NOT bad EQUAL 0)
  message(FATAL_ERROR "non_optimal_ticks = ${bad}")
endif()
# CMake has no floating point: compare via a scaled string comparison in a tiny helper.
execute_process(COMMAND ${PY} -c "import sys; a,b,r=map(float,sys.argv[1:]); sys.exit(0 if a*r < b else 1)" ${sa} ${sb} ${RATIO}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "max_torque_step with transition ${sa} is not ${RATIO}x below ${sb}")
endif()
message(STATUS "max_torque_step ${sa} (transition) vs ${sb} (abrupt)")
