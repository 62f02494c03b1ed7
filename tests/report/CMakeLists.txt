# The report over experiment folders; the browser test runs where Chromium is installed
# (scripts/install-deps --report) and is skipped elsewhere.
pickahead_test(test_report test_report.cpp test_report_browser.cpp)
target_link_libraries(test_report PRIVATE pickahead::report pickahead::image)
target_include_directories(test_report PRIVATE ${PROJECT_SOURCE_DIR}/src/report)  # html.hpp's helpers
