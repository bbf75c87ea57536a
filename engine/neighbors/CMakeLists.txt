add_library(qdstar_neighbors INTERFACE)
add_library(qdstar::neighbors ALIAS qdstar_neighbors)
target_include_directories(qdstar_neighbors INTERFACE ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_neighbors INTERFACE qdstar::core OpenMP::OpenMP_CXX)
