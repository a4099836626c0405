add_executable(stage_bench stage_bench.cpp)
target_link_libraries(stage_bench PRIVATE ipamacs::model benchmark::benchmark)
add_executable(rig_bench rig_bench.cpp)
target_link_libraries(rig_bench PRIVATE ipamacs::model benchmark::benchmark)
