# ipamacs::hw — placeholder until its issue lands; an INTERFACE target so the
# dependency graph is already fixed.
add_library(ipamacs_hw INTERFACE)
add_library(ipamacs::hw ALIAS ipamacs_hw)
target_include_directories(ipamacs_hw INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_hw INTERFACE ipamacs::model PkgConfig::COMEDI)
