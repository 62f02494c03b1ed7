include(GoogleTest)
# LibTorch-free tests run one process per case; each test folder mirrors a source folder.
function(pickahead_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main pickahead_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# LibTorch tests: one binary run as one CTest test (each process loads LibTorch, ~0.7 s). Passive OpenMP
# waiting: with spinning threads, tests slow down 5-20x while other processes load the cores.
function(pickahead_torch_test test_name name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main pickahead_warnings)
  add_test(NAME ${test_name} COMMAND ${name})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endfunction()

# A throwaway PostgreSQL server (scripts/throwaway-postgres) for the tests of the PostgreSQL dataset:
# CTest starts it before the first test that needs it (fixture `postgres`) and stops it after the last.
set(PICKAHEAD_TEST_POSTGRES_STATE ${CMAKE_BINARY_DIR}/postgres-test)
add_test(NAME postgres_start COMMAND ${PROJECT_SOURCE_DIR}/scripts/throwaway-postgres start ${PICKAHEAD_TEST_POSTGRES_STATE})
add_test(NAME postgres_stop COMMAND ${PROJECT_SOURCE_DIR}/scripts/throwaway-postgres stop ${PICKAHEAD_TEST_POSTGRES_STATE})
set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres)
set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres)
# Like pickahead_test, for tests that use the server (tests/common/postgres_test_server.hpp).
function(pickahead_test_with_postgres name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main pickahead_warnings pickahead_test_common PostgreSQL::PostgreSQL)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES FIXTURES_REQUIRED postgres
                       ENVIRONMENT PICKAHEAD_TEST_POSTGRES_STATE=${PICKAHEAD_TEST_POSTGRES_STATE})
endfunction()
find_package(PostgreSQL REQUIRED)

# Fakes shared by the test folders (tests/common), e.g. the scripted robot of the loop tests.
add_library(pickahead_test_common INTERFACE)
target_include_directories(pickahead_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)

add_subdirectory(core)
add_subdirectory(stats)
add_subdirectory(plot)
add_subdirectory(image)
add_subdirectory(robot)
add_subdirectory(sim)
add_subdirectory(data)
add_subdirectory(models)
add_subdirectory(rewards)
add_subdirectory(agent)
add_subdirectory(prediction)
add_subdirectory(planning)
add_subdirectory(learning)
add_subdirectory(experiments)
add_subdirectory(report)
add_subdirectory(cli)

# `make reproduce QUICK=1`: the whole pipeline at toy sizes, then resuming it (about 2 minutes).
add_test(NAME reproduce_quick
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_reproduce_quick.sh $<TARGET_FILE:pickahead>
                 ${CMAKE_BINARY_DIR}/reproduce-quick)
set_tests_properties(reproduce_quick PROPERTIES TIMEOUT 900 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
