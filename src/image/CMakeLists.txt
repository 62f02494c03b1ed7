add_library(pickahead_image orthographic_image.cpp png_codec.cpp png_io.cpp format_exact.cpp colormap.cpp transition_grid.cpp)
add_library(pickahead::image ALIAS pickahead_image)
target_link_libraries(pickahead_image PUBLIC pickahead::core PRIVATE PNG::PNG pickahead_warnings)
