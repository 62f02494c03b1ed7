# One file per subcommand (command.hpp), the shared options in options.cpp.
add_executable(pickahead main.cpp options.cpp config_options.cpp model_options.cpp config_command.cpp experiment_list.cpp render.cpp run.cpp collect.cpp train.cpp train_follow.cpp dataset.cpp eval.cpp predict.cpp experiment.cpp planning.cpp report.cpp
                         box_and_blocks_experiment.cpp subprocess.cpp timing.cpp launch.cpp physics.cpp)
target_link_libraries(pickahead PRIVATE pickahead::experiments pickahead::experiments_learned pickahead::report pickahead::learning pickahead::sim CLI11::CLI11
                                        pickahead_warnings)
