add_library(pickahead_learning training_set.cpp manipulation_training.cpp collect_config.cpp collector.cpp exploring_policy.cpp retraining.cpp
                               shift_reward.cpp transition_pairs.cpp published_models.cpp follow_training.cpp
                               transition_training.cpp transition_trainer.cpp transition_checkpoint.cpp
                               transition_validation.cpp data_parallel.cpp)
add_library(pickahead::learning ALIAS pickahead_learning)
target_link_libraries(pickahead_learning PUBLIC pickahead::agent_learned pickahead::prediction_learned pickahead::data pickahead::models
                                         PRIVATE pickahead_warnings)
target_precompile_headers(pickahead_learning PRIVATE <torch/torch.h>)
set_source_files_properties(training_set.cpp collect_config.cpp collector.cpp exploring_policy.cpp retraining.cpp shift_reward.cpp
                            transition_pairs.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

# Data parallelism over c10d with Gloo (data_parallel.cpp): Debian's libtorch ships the c10d headers and
# exports them from libtorch_cpu; its ProcessGroupGloo.hpp includes <gloo/...> (libgloo-dev) and is only
# complete with USE_C10D_GLOO.
find_path(GLOO_INCLUDE_DIR gloo/algorithm.h REQUIRED)
target_include_directories(pickahead_learning PRIVATE ${GLOO_INCLUDE_DIR})
target_compile_definitions(pickahead_learning PRIVATE USE_C10D_GLOO)
