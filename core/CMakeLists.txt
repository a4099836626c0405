# ipamacs::core — header-only helpers with no dependency, below every other folder: the
# bounded reading of input files (input_file.h) shared by controller/ and identification/.
add_library(ipamacs_core INTERFACE)
add_library(ipamacs::core ALIAS ipamacs_core)
target_include_directories(ipamacs_core INTERFACE ${PROJECT_SOURCE_DIR})
