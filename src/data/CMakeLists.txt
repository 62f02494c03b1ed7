find_package(SQLite3 REQUIRED)

add_library(pickahead_data dataset.cpp export.cpp sqlite.cpp)
add_library(pickahead::data ALIAS pickahead_data)
target_link_libraries(pickahead_data PUBLIC pickahead::image PRIVATE SQLite::SQLite3 pickahead_warnings)
# Recorded in each new dataset's meta table (pickahead_version).
target_compile_definitions(pickahead_data PRIVATE PICKAHEAD_VERSION="${PROJECT_VERSION}")
