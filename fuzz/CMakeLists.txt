# Fuzz targets. With -DHQP_FUZZ=ON (clang, `make fuzz`) each is a
# libFuzzer program; otherwise each is a replay program that ctest runs over
# the seed corpus and the regression inputs, so every input that ever found a
# bug stays in `make test` (and in `make test-sanitize`).
set(HQP_FUZZ_TARGETS problem-file scenario-file solvers)
set(hqp_fuzz_libs_problem-file hqp_io)
set(hqp_fuzz_libs_scenario-file hqp_scenario yaml-cpp)
set(hqp_fuzz_sources_scenario-file scenario-mutator.cpp)
set(hqp_fuzz_libs_solvers hqp_backends hqp_io)
# Inputs kept elsewhere in the tree that seed a target too.
set(hqp_fuzz_seeds_problem-file ${PROJECT_SOURCE_DIR}/tests/data)
set(hqp_fuzz_seeds_scenario-file ${PROJECT_SOURCE_DIR}/scenarios ${PROJECT_SOURCE_DIR}/tests/data/bad-scenario.yaml)
foreach(t IN LISTS HQP_FUZZ_TARGETS)
  if(HQP_FUZZ)
    add_executable(fuzz-${t} fuzz-${t}.cpp ${hqp_fuzz_sources_${t}})
    target_link_options(fuzz-${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz-${t} PRIVATE ${hqp_fuzz_libs_${t}})
  elseif(HQP_BUILD_TESTS)
    add_executable(replay-${t} fuzz-${t}.cpp replay-main.cpp ${hqp_fuzz_sources_${t}})
    target_link_libraries(replay-${t} PRIVATE ${hqp_fuzz_libs_${t}})
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${hqp_fuzz_seeds_${t}})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz.replay.${t} COMMAND replay-${t} ${inputs})
    if(hqp_fuzz_sources_${t})  # a custom mutator: mutants of the seeds too
      add_test(NAME fuzz.mutants.${t} COMMAND replay-${t} --mutations 40 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                                              ${hqp_fuzz_seeds_${t}})
    endif()
    # Every solver (and the native solver's damped mode, exact and soft); in Debug (the sanitizer build) without ProxQP, whose
    # unoptimised templates take minutes on the corpus there.
    if(CMAKE_BUILD_TYPE STREQUAL "Debug")
      set(solvers "native,native-damped,native-soft,qpoases,eiquadprog")
    else()
      set(solvers "native,native-damped,native-soft,proxqp,qpoases,eiquadprog")
    endif()
    set_tests_properties(fuzz.replay.${t} PROPERTIES ENVIRONMENT "HQP_FUZZ_SOLVERS=${solvers}")
  endif()
endforeach()
