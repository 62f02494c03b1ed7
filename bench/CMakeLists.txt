# Google Benchmark programs: run build/bench/pickahead_bench (Release build).
add_executable(pickahead_bench bench_sim.cpp bench_image.cpp bench_reward_uncertainty.cpp bench_transition.cpp
                               bench_manipulation.cpp bench_planning.cpp bench_torch_runtime.cpp)
target_link_libraries(pickahead_bench PRIVATE benchmark::benchmark pickahead::sim pickahead::agent_learned
                                              pickahead::planning_learned pickahead::prediction_learned
                                              pickahead_warnings)
# The shipped models (bench_reward_uncertainty.cpp loads models/manipulation.pt).
target_compile_definitions(pickahead_bench PRIVATE PICKAHEAD_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
