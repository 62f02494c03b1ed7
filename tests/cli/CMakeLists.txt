pickahead_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE pickahead::image nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>")
add_dependencies(test_cli pickahead)
# The shipped models (the learned policies in the simulation).
target_compile_definitions(test_cli PRIVATE PICKAHEAD_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                                            PICKAHEAD_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/configs")

# `pickahead config` and the options generated from the configs' schemas; docs/config.md against them.
pickahead_test(test_cli_config test_cli_config.cpp)
target_link_libraries(test_cli_config PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli_config PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>"
                                                   PICKAHEAD_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
add_dependencies(test_cli_config pickahead)
