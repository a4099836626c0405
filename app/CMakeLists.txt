# The thin CLI: one executable, subcommands; logic lives in the libraries.
add_executable(ipamacs main.cpp cli_checks.cpp json_out.cpp metadata.cpp calibrate.cpp contact.cpp experiment.cpp fit.cpp fit_motor.cpp fit_rig.cpp hw_info.cpp output_file.cpp plot.cpp rt_check.cpp run.cpp run_options.cpp simulate.cpp tune.cpp validate.cpp view.cpp)
target_link_libraries(ipamacs PRIVATE nlohmann_json::nlohmann_json ipamacs::live ipamacs::model ipamacs::controller ipamacs::session ipamacs::hw_rig ipamacs::identification ipamacs::experiments ipamacs::tuning CLI11::CLI11)
# `emulate gcs`: the GCS emulator (hw/gcs).
target_sources(ipamacs PRIVATE emulate.cpp)
target_link_libraries(ipamacs PRIVATE ipamacs::hw_gcs_emulator)
# No source path is baked in: the CLI finds its data relative to itself (core/data_dir.h).
target_compile_definitions(ipamacs PRIVATE IPAMACS_VERSION="${PROJECT_VERSION}")
install(TARGETS ipamacs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
