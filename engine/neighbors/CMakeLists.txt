add_library(qdstar_neighbors STATIC select.cpp)
add_library(qdstar::neighbors ALIAS qdstar_neighbors)
target_include_directories(qdstar_neighbors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_neighbors PRIVATE qdstar::warnings PUBLIC qdstar::options qdstar::core OpenMP::OpenMP_CXX)
# The distance filter vectorises only with selects free of floating-point traps (the code never
# enables traps); IEEE results are unchanged.
set_source_files_properties(select.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
