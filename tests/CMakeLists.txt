include(GoogleTest)
# LibTorch-free tests run one process per case; each test folder mirrors a source folder.
function(pickahead_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main pickahead_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# Fakes shared by the test folders (tests/common), e.g. the scripted robot of the loop tests.
add_library(pickahead_test_common INTERFACE)
target_include_directories(pickahead_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)

add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(robot)
add_subdirectory(sim)
add_subdirectory(data)
add_subdirectory(models)
add_subdirectory(agent)
add_subdirectory(learning)
add_subdirectory(experiments)
add_subdirectory(report)
add_subdirectory(cli)
