add_executable(pickahead main.cpp)
target_link_libraries(pickahead PRIVATE pickahead::experiments pickahead::learning pickahead::sim CLI11::CLI11
                                        pickahead_warnings)
