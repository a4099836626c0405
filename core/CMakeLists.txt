# ipamacs::core — header-only helpers with no dependency, below every other folder: the
# bounded reading of input files (input_file.h), the force-sensor calibration and its law
# (force_calibration.h), R² (r_squared.h) and the number formatter (number_format.h), each
# written once and used by model/, controller/, identification/, hw/ and the layers above.
add_library(ipamacs_core INTERFACE)
add_library(ipamacs::core ALIAS ipamacs_core)
target_include_directories(ipamacs_core INTERFACE ${IPAMACS_INCLUDES})

# ipamacs::core_toml — the one TOML reading layer (toml_reader.h: located syntax errors,
# typed values, ranges, unknown-key/table errors) over toml++ (header-only), for the rig
# file (model/), its hardware sections (hw/) and the gains file (controller/). Apart from
# ipamacs::core so that core stays free of any dependency.
add_library(ipamacs_core_toml STATIC toml_reader.cpp)
add_library(ipamacs::core_toml ALIAS ipamacs_core_toml)
target_include_directories(ipamacs_core_toml PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_core_toml PUBLIC tomlplusplus::tomlplusplus)
