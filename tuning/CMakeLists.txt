# ipamacs::tuning — placeholder until its issue lands; an INTERFACE target so the
# dependency graph is already fixed.
add_library(ipamacs_tuning INTERFACE)
add_library(ipamacs::tuning ALIAS ipamacs_tuning)
target_include_directories(ipamacs_tuning INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_tuning INTERFACE ipamacs::controller NLopt::nlopt)
