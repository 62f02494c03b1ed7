add_library(pickahead_learning training_set.cpp manipulation_training.cpp collector.cpp transition_pairs.cpp
                               published_models.cpp follow_training.cpp
                               transition_training.cpp)
add_library(pickahead::learning ALIAS pickahead_learning)
target_link_libraries(pickahead_learning PUBLIC pickahead::agent_learned pickahead::data pickahead::models
                                         PRIVATE pickahead_warnings)
target_precompile_headers(pickahead_learning PRIVATE <torch/torch.h>)
set_source_files_properties(training_set.cpp collector.cpp transition_pairs.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
