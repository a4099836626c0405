add_executable(stage_bench stage_bench.cpp)
    target_link_libraries(stage_bench PRIVATE ipamacs::model benchmark::benchmark)
        target_include_directories(stage_bench PRIVATE ${
            PROJECT_SOURCE_DIR}) add_executable(rig_bench rig_bench.cpp)
            target_link_libraries(rig_bench PRIVATE ipamacs::model benchmark::benchmark)
                add_executable(control_bench control_bench.cpp) target_link_libraries(
                    control_bench PRIVATE ipamacs::controller ipamacs::hw_sim benchmark::benchmark)
                    target_compile_definitions(
                        control_bench PRIVATE IPAMACS_SOURCE_DIR = "${PROJECT_SOURCE_DIR}")
