# SVG plots (lines, two y axes with error bars and fitted curves, bars); no plotting library needed.
add_library(pickahead_plot plot.cpp)
add_library(pickahead::plot ALIAS pickahead_plot)
target_link_libraries(pickahead_plot PUBLIC pickahead::core PRIVATE pickahead_warnings)
