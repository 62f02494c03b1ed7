# The HTML report over the experiments' --out folders: tables, plots (plot/plot.hpp) and pictures.
add_library(pickahead_report report.cpp html.cpp)
add_library(pickahead::report ALIAS pickahead_report)
target_link_libraries(pickahead_report PUBLIC pickahead::experiments_learned PRIVATE pickahead_warnings)
