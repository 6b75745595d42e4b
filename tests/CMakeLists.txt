find_package(GTest REQUIRED)
include(GoogleTest)

function(hqp_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

hqp_test(test-cascade test-cascade.cpp)
target_link_libraries(test-cascade PRIVATE hqp_backends hqp_io)
target_compile_definitions(test-cascade PRIVATE HQP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

add_executable(hqp-stress stress.cpp)  # `make stress`, not a ctest
target_link_libraries(hqp-stress PRIVATE hqp_backends hqp_io)

# Random scenarios through the runner (`make scenarios-stress`: 200; make test: 20).
if(HQP_ALLOCATION_TESTS)
  add_executable(hqp-scenario-stress scenario-stress.cpp)
  target_link_libraries(hqp-scenario-stress PRIVATE hqp_scenario hqp_formulations hqp_sim hqp_backends hqp_alloc_counter nlohmann_json::nlohmann_json)
  add_test(NAME scenarios.stress COMMAND hqp-scenario-stress --scenarios 20 --seed 7 --quiet)
endif()

hqp_test(test-conflicts test-conflicts.cpp)
target_link_libraries(test-conflicts PRIVATE hqp_backends hqp_io)
hqp_test(test-impossible test-impossible.cpp)
target_link_libraries(test-impossible PRIVATE hqp_formulations hqp_sim hqp_backends)

hqp_test(test-soak test-soak.cpp)
target_link_libraries(test-soak PRIVATE hqp_formulations hqp_sim hqp_backends hqp_io)
if(HQP_ALLOCATION_TESTS)
  target_link_libraries(test-soak PRIVATE hqp_alloc_counter)
  target_compile_definitions(test-soak PRIVATE HQP_COUNT_ALLOCATIONS)
endif()

hqp_test(test-native test-native.cpp)
target_link_libraries(test-native PRIVATE hqp_backends hqp_io)
target_compile_definitions(test-native PRIVATE HQP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

hqp_test(test-robot test-robot.cpp)
target_link_libraries(test-robot PRIVATE hqp_formulations hqp_sim hqp_backends)
hqp_test(test-contacts test-contacts.cpp)
target_link_libraries(test-contacts PRIVATE hqp_formulations hqp_backends)
hqp_test(test-contact-plant test-contact-plant.cpp)
target_link_libraries(test-contact-plant PRIVATE hqp_formulations hqp_backends hqp_sim)
hqp_test(test-mujoco-plant test-mujoco-plant.cpp)
target_link_libraries(test-mujoco-plant PRIVATE hqp_mujoco hqp_mujoco_lib)

if(HQP_ALLOCATION_TESTS)
  hqp_test(test-no-alloc test-no-alloc.cpp)
  target_link_libraries(test-no-alloc PRIVATE hqp_formulations hqp_sim hqp_backends hqp_transitions hqp_alloc_counter)
endif()

hqp_test(test-problem-file test-problem-file.cpp)
target_link_libraries(test-problem-file PRIVATE hqp_io)

# ---------------------------------------------------------------- the hqp tool
set(HQP_BIN $<TARGET_FILE:hqp>)
set(PROBLEM ${PROJECT_SOURCE_DIR}/examples/problems/panda-like-7dof.json)
foreach(solver eiquadprog proxqp qpoases)
  add_test(NAME cli.solve.${solver} COMMAND ${HQP_BIN} solve ${PROBLEM} --solver ${solver} --json)
  set_tests_properties(cli.solve.${solver} PROPERTIES
    PASS_REGULAR_EXPRESSION "\"iterations\": [1-9][0-9]*.*\"status\": \"optimal\".*\"solve_time_us\"")
endforeach()
add_test(NAME cli.solve.default COMMAND ${HQP_BIN} solve ${PROBLEM})
set_tests_properties(cli.solve.default PROPERTIES PASS_REGULAR_EXPRESSION "status: optimal.*ee_position")
# Broken inputs: a clear message and a non-zero exit (a crash would fail the regex or the exit check).
set(BAD ${CMAKE_CURRENT_SOURCE_DIR}/data)
foreach(case truncated:malformed wrong-size:expected.7.numbers lower-above-upper:lower.0.*upper
             late-hard:only.the.first.level nan:malformed)
  string(REPLACE ":" ";" parts ${case})
  list(GET parts 0 file)
  list(GET parts 1 regex)
  add_test(NAME cli.reject.${file} COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN} -DARGS=solve\;${BAD}/${file}.json
           -DEXPECT=${regex} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
endforeach()
add_test(NAME cli.reject.missing-file COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN} -DARGS=solve\;/no/such.json
         -DEXPECT=cannot.open -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.unknown-solver COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN} -DARGS=solve\;${PROBLEM}\;--solver\;gurobi
         -DEXPECT=unknown.solver -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.time-budget-of-a-cascade COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
         -DARGS=solve\;${PROBLEM}\;--solver\;proxqp\;--time-budget\;0.01
         -DEXPECT=native.solver.only -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.solve.damped-native COMMAND ${HQP_BIN} solve ${PROBLEM} --damping 0.1 --json)
set_tests_properties(cli.solve.damped-native PROPERTIES PASS_REGULAR_EXPRESSION "\"solver\": \"native\"")
add_test(NAME cli.solve.damped COMMAND ${HQP_BIN} solve ${PROBLEM} --solver eiquadprog --damping 0.1 --json)
set_tests_properties(cli.solve.damped PROPERTIES PASS_REGULAR_EXPRESSION "\"status\": \"optimal\"")
# A hard level whose rows cannot hold together: every solver says so and
# names the rows (eiquadprog's dual active set cycled without end on this
# one when given the rows as constraints).
foreach(solver native eiquadprog qpoases)
  add_test(NAME cli.solve.conflict.${solver} COMMAND ${HQP_BIN} solve
           ${CMAKE_CURRENT_SOURCE_DIR}/data/eiquadprog-cycling-infeasible-hard.json --solver ${solver} --json)
  set_tests_properties(cli.solve.conflict.${solver} PROPERTIES TIMEOUT 20
                       PASS_REGULAR_EXPRESSION "\"certified\": true.*\"name\": \"conflict0.row1\"|\"name\": \"conflict0.row1\".*\"certified\": true")
endforeach()
add_test(NAME cli.solve.time-budget COMMAND ${HQP_BIN} solve ${PROBLEM} --time-budget 1 --json)
set_tests_properties(cli.solve.time-budget PROPERTIES PASS_REGULAR_EXPRESSION "\"status\": \"optimal\"")
add_test(NAME example.id-controller COMMAND $<TARGET_FILE:example-id-controller>)
set_tests_properties(example.id-controller PROPERTIES PASS_REGULAR_EXPRESSION "position error after 1 s: 0\\.[0-9]+ mm")
add_test(NAME cli.bench.quick COMMAND ${HQP_BIN} bench --quick --filter panda-id --json)
set_tests_properties(cli.bench.quick PROPERTIES PASS_REGULAR_EXPRESSION "\"solver\": \"native\".*\"solver\": \"qpoases-cold\"")
add_test(NAME cli.bench.alone COMMAND ${HQP_BIN} bench --quick --alone --filter panda-id/steady --json)
set_tests_properties(cli.bench.alone PROPERTIES PASS_REGULAR_EXPRESSION "\"case\": \"panda-id/steady\".*\"ticks\": 100")
add_test(NAME cli.bench.alternatives COMMAND ${HQP_BIN} bench --quick --filter "panda-id/steady/native$|panda-id/swap/eiquadprog" --json)
set_tests_properties(cli.bench.alternatives PROPERTIES
  PASS_REGULAR_EXPRESSION "\"case\": \"panda-id/steady\",[^}]*\"solver\": \"native\"[^{]*{[^}]*\"case\": \"panda-id/swap\",[^}]*\"solver\": \"eiquadprog\""
  FAIL_REGULAR_EXPRESSION "native-damped|qpoases|proxqp|tsid|panda-id/steady +eiquadprog|panda-id/swap +native")
add_test(NAME cli.demo.short COMMAND ${HQP_BIN} demo --ticks 400 --no-plots --out ${CMAKE_CURRENT_BINARY_DIR}/demo-out)
set_tests_properties(cli.demo.short PROPERTIES PASS_REGULAR_EXPRESSION " 0 non-optimal ticks")

# ---------------------------------------------------------------- find_package(hqp) on the installed tree
add_test(NAME package.find_package COMMAND ${CMAKE_COMMAND}
  -DBUILD=${PROJECT_BINARY_DIR} -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-tree
  -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/package -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package-build
  "-DDEPS=${CMAKE_PREFIX_PATH}" -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
set_tests_properties(package.find_package PROPERTIES PASS_REGULAR_EXPRESSION "consumer ok" TIMEOUT 600)

hqp_test(test-transitions test-transitions.cpp)
hqp_test(test-transition-requests test-transition-requests.cpp)
target_link_libraries(test-transition-requests PRIVATE hqp_transitions hqp_backends hqp_io)
target_link_libraries(test-transitions PRIVATE hqp_transitions hqp_backends hqp_io)

hqp_test(test-robot-transitions test-robot-transitions.cpp)
target_link_libraries(test-robot-transitions PRIVATE hqp_formulations hqp_sim hqp_backends hqp_io)

hqp_test(test-avoidance test-avoidance.cpp)
target_link_libraries(test-avoidance PRIVATE hqp_formulations hqp_sim hqp_backends)
hqp_test(test-obstacle test-obstacle.cpp)
target_link_libraries(test-obstacle PRIVATE hqp_formulations hqp_sim hqp_backends)

# ---------------------------------------------------------------- scenario runs (shortened)
# Each scenario shortened, with and without transitions, then checked by
# check-runs.py: the torque step ratio, no allocation (where counted), torque
# and joint limits, obstacle distance and collision without avoidance, and
# for the singularity a bounded run that keeps tracking where it can.
if(HQP_ALLOCATION_TESTS)
  set(counted 1)
else()
  set(counted 0)
endif()
# The same on MuJoCo (--plant mujoco: run.<name>.mujoco.*), checked the same way.
foreach(plant aba mujoco)
  if(plant STREQUAL "aba")
    set(tag "")
  else()
    set(tag ".${plant}")
  endif()
  foreach(sc joint_limit:2.5 singularity:6.5 obstacle:4 swap:7)
    string(REPLACE ":" ";" parts ${sc})
    list(GET parts 0 name)
    list(GET parts 1 secs)
    set(o ${CMAKE_CURRENT_BINARY_DIR}/runs/${name}${tag})
    set(yaml ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml)
    set(run ${HQP_BIN} run ${yaml} --plant ${plant} --duration ${secs} --no-plots)
    add_test(NAME run.${name}${tag}.transition COMMAND ${run} --out ${o}/with)
    add_test(NAME run.${name}${tag}.abrupt COMMAND ${run} --no-transition --out ${o}/without)
    set(extra)
    set(setups run.${name}${tag}.transition run.${name}${tag}.abrupt)
    if(name STREQUAL "obstacle")
      add_test(NAME run.${name}${tag}.no-avoidance COMMAND ${run} --no-avoidance --out ${o}/no-avoidance)
      list(APPEND setups run.${name}${tag}.no-avoidance)
      set(extra --no-avoidance ${o}/no-avoidance)
    elseif(name STREQUAL "singularity")
      set(extra --singular)
    endif()
    add_test(NAME run.${name}${tag}.check COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-runs.py
             ${o}/with ${o}/without --counted ${counted} ${extra})
    set_tests_properties(${setups} PROPERTIES FIXTURES_SETUP runs.${name}${tag})
    set_tests_properties(run.${name}${tag}.check PROPERTIES FIXTURES_REQUIRED runs.${name}${tag})
  endforeach()
endforeach()
# The legged scenarios (a floating base on the contact plant, a foot lifted
# and put back by lift / place requests), whole, both ways, then checked by
# check-legged-runs.py: torque and force steps 10x below the abrupt run's,
# forces in their cones, the contact off and unloaded, then back on where it
# was lifted, references tracked, no allocation (where counted). Under the
# sanitizers the Go2 only (a Talos run takes minutes there).
# talos_lift_foot_wrench: the Talos file with its soles' wrenches as the
# contact variables (type: wrench) instead of four corner forces each.
set(legged_runs go2_lift_leg)
if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  list(APPEND legged_runs talos_lift_foot talos_lift_foot_wrench)
endif()
file(READ ${PROJECT_SOURCE_DIR}/scenarios/talos_lift_foot.yaml talos_yaml)
string(REPLACE "type: surface" "type: wrench" talos_yaml "${talos_yaml}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/talos_lift_foot_wrench.yaml "${talos_yaml}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/talos_lift_foot.yaml)
foreach(name ${legged_runs})
  set(o ${CMAKE_CURRENT_BINARY_DIR}/runs/${name})
  set(yaml ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml)
  if(name STREQUAL "talos_lift_foot_wrench")
    set(yaml ${CMAKE_CURRENT_BINARY_DIR}/${name}.yaml)
  endif()
  add_test(NAME run.${name}.transition COMMAND ${HQP_BIN} run ${yaml} --no-plots --out ${o}/with)
  add_test(NAME run.${name}.abrupt COMMAND ${HQP_BIN} run ${yaml} --no-plots --no-transition --out ${o}/without)
  add_test(NAME run.${name}.check COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check-legged-runs.py
           ${o}/with ${o}/without --places 1 --counted ${counted})
  set_tests_properties(run.${name}.transition run.${name}.abrupt PROPERTIES FIXTURES_SETUP runs.${name})
  set_tests_properties(run.${name}.check PROPERTIES FIXTURES_REQUIRED runs.${name})
endforeach()
# Values the parser passes but the run refuses, and files or output
# directories that cannot be used: a message naming the file, exit 2, no abort.
set(BADS ${CMAKE_CURRENT_SOURCE_DIR}/bad-scenarios)
foreach(case bad-rate-inf:7:.rate_hz:.is.not.finite bad-empty-level:23:.stack.1.:.a.level.needs.at.least.one.task
             bad-task-twice:23:.stack.1.:.task.'ee'.appears.twice.in.the.stack)
  string(REPLACE ":" ";" parts ${case})
  list(GET parts 0 file)
  list(GET parts 1 regex)
  add_test(NAME cli.reject.${file} COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
           -DARGS=run\;${BADS}/${file}.yaml\;--no-plots\;--out\;${CMAKE_CURRENT_BINARY_DIR}/bad-out
           -DEXPECT=${file}.yaml:.*${regex} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
endforeach()
# Checked when loaded, before the first tick: file, line, field and cause.
foreach(case
    "bad-duration-huge:4: duration: duration x rate_hz = 2000000000000000 ticks; `hqp run` runs at most 2000000"
    "bad-rate-huge:4: duration: duration x rate_hz = 4000000000 ticks"
    "bad-at-after-end:12: transitions.0..at: must be within .0, 4.000000. s, the run's duration"
    "bad-at-negative:12: transitions.0..at: must be within"
    "bad-key-misspelt:11: transition: unknown key .did you mean 'transitions'.."
    "bad-limit-unknown-joint:11: joint_limits.limits_deg: unknown joint 'panda_joint9' .joints: panda_joint1,"
    "bad-motion-start-nan:7: tasks.0..motion.start: is not finite"
    "bad-reorder-leaves-out:12: transitions.0..order: must hold exactly the tasks of the stack, once each; the stack then holds ..ee., .posture.."
    "bad-duration-nan:12: transitions.0..duration: is not finite"
    "bad-duration-negative:12: transitions.0..duration: must be >= 0"
    "bad-insert-level:12: transitions.0..level: level 7 out of range .0, 2."
    "bad-replace-gone:13: transitions.1..task: task 'posture' is not in the stack; the stack then holds ..ee.."
    "bad-key-for-type:12: transitions.0..level: unknown key; known here: at, type, duration, profile, task"
    "bad-nesting:11: nested deeper than 64 levels of brackets"
    "bad-floating-base:2: robot: 'go2' has a floating base: give its"
    "bad-contacts-fixed-base:6: contacts: 'panda' is fixed to the world; contacts need a floating base"
    "bad-com-fixed-base:6: tasks.0..type: a 'com' task needs a floating-base robot"
    "bad-wrench-facets:7: contacts.1.: contact 'right_sole': a wrench's cone has 4 friction faces .facets = 4."
    "bad-motion-order:7: tasks.0..motion.1..start: starts before the piece before it ends"
    "bad-lift-unknown-contact:17: transitions.0..contact: unknown contact 'FX' .contacts: FL, FR, RL, RR."
    "bad-lift-twice:18: transitions.1..contact: contact 'FL' is off by then .lifted before."
    "bad-place-contact-on:17: transitions.0..contact: contact 'FL' is on by then .not lifted before."
    "bad-lift-at-start:17: transitions.0..at: a contact change that shifts the centre of mass starts after the first tick"
    "bad-lift-during-com-motion:17: transitions.0..at: the centre-of-mass task 'com' follows its motion until 1.5"
    "bad-soft-hold-strict:5: soft_hold: applies to the damped mode only: set damping > 0"
    "bad-reorder-split:10: transitions.0..order: task 'ee' is split against singularities and keeps its rank in a reorder; here it would move against 'posture'")
  string(FIND "${case}" ":" colon)
  string(SUBSTRING "${case}" 0 ${colon} file)
  string(SUBSTRING "${case}" ${colon} -1 regex)
  string(REPLACE " " "." regex "${regex}")
  add_test(NAME cli.reject.${file} COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
           -DARGS=run\;${BADS}/${file}.yaml\;--no-plots\;--out\;${CMAKE_CURRENT_BINARY_DIR}/bad-out
           -DEXPECT=${file}.yaml${regex} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
endforeach()
# A file over the size limit (written here: 2 MiB of comments) is refused before parsing.
string(REPEAT "# padding padding padding padding padding padding padding padding\n" 33000 padding)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad-huge.yaml "${padding}")
add_test(NAME cli.reject.bad-huge COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
         -DARGS=run\;${CMAKE_CURRENT_BINARY_DIR}/bad-huge.yaml\;--no-plots\;--out\;${CMAKE_CURRENT_BINARY_DIR}/bad-out
         -DEXPECT=bad-huge.yaml:.[0-9]+.bytes..scenario.files.are.limited.to.1048576.bytes
         -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.scenario-is-a-directory COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
         -DARGS=run\;${BADS}\;--no-plots\;--out\;${CMAKE_CURRENT_BINARY_DIR}/bad-out
         -DEXPECT=is.a.directory -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.out-not-creatable COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN}
         -DARGS=run\;${PROJECT_SOURCE_DIR}/scenarios/joint_limit.yaml\;--no-plots\;--duration\;0.01\;--out\;${BADS}/bad-rate-inf.yaml/out
         -DEXPECT=output.directory -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.bad-scenario COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN} -DARGS=run\;${BAD}/bad-scenario.yaml
         -DEXPECT=bad-scenario.yaml:[0-9]+:.*unknown.task -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)
add_test(NAME cli.reject.non-utf8-scenario COMMAND ${CMAKE_COMMAND} -DCMD=${HQP_BIN} -DARGS=run\;${BAD}/bad-utf8-scenario.yaml
         -DEXPECT=bad-utf8-scenario.yaml:4:.*not.valid.UTF-8 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect-failure.cmake)

hqp_test(test-transition-properties test-transition-properties.cpp)
target_link_libraries(test-transition-properties PRIVATE hqp_transitions hqp_backends)

hqp_test(test-transition-finish test-transition-finish.cpp)
target_link_libraries(test-transition-finish PRIVATE hqp_transitions hqp_backends)
if(HQP_ALLOCATION_TESTS)
  target_link_libraries(test-transition-finish PRIVATE hqp_alloc_counter)
  target_compile_definitions(test-transition-finish PRIVATE HQP_COUNT_ALLOCATIONS)
endif()

hqp_test(test-joint-bounds test-joint-bounds.cpp)
target_link_libraries(test-joint-bounds PRIVATE hqp_formulations hqp_sim hqp_backends)
