find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)  # libpq, for datasets on a server (postgresql://...)

add_library(pickahead_data dataset.cpp dataset_location.cpp dataset_schema.cpp dataset_images.cpp dataset_actions.cpp
                           dataset_models.cpp export.cpp sql.cpp sqlite.cpp postgres.cpp)
add_library(pickahead::data ALIAS pickahead_data)
target_link_libraries(pickahead_data PUBLIC pickahead::image PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL pickahead_warnings)
# Recorded in each new dataset's meta table (pickahead_version).
target_compile_definitions(pickahead_data PRIVATE PICKAHEAD_VERSION="${PROJECT_VERSION}")
