pickahead_test(test_image test_orthographic_image.cpp test_png_io.cpp test_png_codec.cpp test_colormap.cpp)
target_link_libraries(test_image PRIVATE pickahead::image)
