add_executable(pickahead main.cpp)
target_link_libraries(pickahead PRIVATE pickahead::experiments pickahead::experiments_learned pickahead::learning pickahead::sim CLI11::CLI11
                                        pickahead_warnings)
