# LibTorch networks. LibTorch is found here, not at the top level; GLOBAL makes its imported targets
# visible to the targets that link pickahead::models (agent_learned, tests).
find_package(Torch REQUIRED GLOBAL)

add_library(pickahead_models manipulation_config.cpp model_input.cpp manipulation_model.cpp
                             manipulation_model_handle.cpp torch_runtime.cpp model_metadata.cpp
                             transition_config.cpp transition_model.cpp transition_model_handle.cpp
                             model_archive.cpp)
add_library(pickahead::models ALIAS pickahead_models)
# LibTorch is PUBLIC: manipulation_model.hpp (the LibTorch interface of M) includes it.
target_link_libraries(pickahead_models PUBLIC pickahead::image ${TORCH_LIBRARIES} PRIVATE ${CMAKE_DL_LIBS}
                                              pickahead_warnings)
# torch/torch.h costs ~20 s per translation unit; a precompiled header brings that down.
target_precompile_headers(pickahead_models PRIVATE <torch/torch.h>)
set_source_files_properties(manipulation_config.cpp model_input.cpp model_metadata.cpp transition_config.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
