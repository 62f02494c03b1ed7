# The real `pickahead` executable run as a user would: one test program per subcommand (src/cli), the
# helpers in cli_test_util.hpp.
function(pickahead_cli_test name)
  pickahead_test(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pickahead::image nlohmann_json::nlohmann_json pickahead_test_common)
  target_compile_definitions(${name} PRIVATE PICKAHEAD_EXECUTABLE="$<TARGET_FILE:pickahead>"
                                             # The shipped models (the learned policies in the simulation).
                                             PICKAHEAD_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
                                             PICKAHEAD_CONFIGS_DIR="${PROJECT_SOURCE_DIR}/configs"
                                             PICKAHEAD_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
  add_dependencies(${name} pickahead)
endfunction()

# config: `pickahead config`, `experiment list` and the options generated from the configs' schemas.
foreach(subcommand main run eval render dataset train launch planning predict experiment box_and_blocks_experiment config)
  pickahead_cli_test(test_cli_${subcommand})
endforeach()
