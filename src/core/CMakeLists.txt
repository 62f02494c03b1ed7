add_library(pickahead_core types.cpp config.cpp config_schema.cpp provenance.cpp text.cpp progress.cpp atomic_file.cpp
                          resumable_results.cpp)
add_library(pickahead::core ALIAS pickahead_core)
target_include_directories(pickahead_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(pickahead_core PUBLIC nlohmann_json::nlohmann_json PRIVATE pickahead_warnings)
# provenance(): the commit of this source tree, asked of git at run time.
set_source_files_properties(provenance.cpp PROPERTIES COMPILE_DEFINITIONS "PICKAHEAD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
