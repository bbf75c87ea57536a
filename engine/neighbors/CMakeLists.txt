add_library(qdstar_neighbors INTERFACE)
add_library(qdstar::neighbors ALIAS qdstar_neighbors)
target_include_directories(qdstar_neighbors INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_neighbors INTERFACE qdstar::core OpenMP::OpenMP_CXX)
