# The tests forge databases with raw SQL, so they link SQLite themselves; the imported target of
# src/data's find_package is not visible here.
find_package(SQLite3 REQUIRED)
pickahead_test_with_postgres(test_data test_dataset.cpp test_crash_consistency.cpp test_export.cpp)
target_include_directories(test_data PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_data PRIVATE pickahead::data SQLite::SQLite3)
