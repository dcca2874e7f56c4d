# Google Benchmark programs: run by hand (scripts/bench.sh), never as timed tests.
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE formation_core formation_scenario benchmark::benchmark)
