# LibTorch tests: one binary, one process (each LibTorch executable takes ~0.7 s to start).
add_executable(test_models test_manipulation_model.cpp test_torch_runtime.cpp test_transition_model.cpp
                           test_model_configs.cpp test_shipped_models.cpp)
# The checks every config schema must pass.
target_include_directories(test_models PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_link_libraries(test_models PRIVATE pickahead::models GTest::gtest_main pickahead_warnings)
target_compile_definitions(test_models PRIVATE PICKAHEAD_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                                              PICKAHEAD_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
add_test(NAME models COMMAND test_models)
# Passive OpenMP waiting: with spinning threads, tests slow down 5-20x while other processes load the cores.
set_tests_properties(models PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
