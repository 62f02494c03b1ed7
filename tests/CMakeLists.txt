include(GoogleTest)
# LibTorch-free tests run one process per case; each test folder mirrors a source folder.
function(pickahead_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main pickahead_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(sim)
add_subdirectory(agent)
add_subdirectory(experiments)
add_subdirectory(cli)
