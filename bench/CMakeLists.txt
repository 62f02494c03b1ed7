# Google Benchmark programs: run build/bench/pickahead_bench (Release build).
add_executable(pickahead_bench bench_sim.cpp)
target_link_libraries(pickahead_bench PRIVATE benchmark::benchmark pickahead::sim pickahead_warnings)
