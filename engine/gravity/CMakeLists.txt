add_library(qdstar_gravity STATIC tree.cpp)
add_library(qdstar::gravity ALIAS qdstar_gravity)
target_include_directories(qdstar_gravity PUBLIC ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_gravity PRIVATE qdstar::warnings OpenMP::OpenMP_CXX PUBLIC qdstar::options)
