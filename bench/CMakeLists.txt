# Google Benchmark programs: run by hand (scripts/bench.sh), never as timed tests.
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE formation_core formation_scenario benchmark::benchmark)

# The bare Fast DDS lockstep reference (issue 9 item 6): the project's processes, topics, types
# and QoS with trivial maths; bench/bare_lockstep.py runs it, bench/bench_run.py compares.
add_executable(formation-bare bare_lockstep.cpp)
target_link_libraries(formation-bare PRIVATE formation_dds formation_idl fastrtps fastcdr CLI11::CLI11 spdlog::spdlog)
