add_executable(stage_bench stage_bench.cpp)
target_link_libraries(stage_bench PRIVATE ipamacs::model benchmark::benchmark)
