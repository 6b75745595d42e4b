find_package(GTest REQUIRED)
include(GoogleTest)

function(hqp_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

hqp_test(test-cascade test-cascade.cpp)
target_link_libraries(test-cascade PRIVATE hqp_backends)

hqp_test(test-robot test-robot.cpp)
target_link_libraries(test-robot PRIVATE hqp_robot)

hqp_test(test-no-alloc test-no-alloc.cpp alloc-counter.cpp)
target_link_libraries(test-no-alloc PRIVATE hqp_robot)
