add_library(qdstar_gravity STATIC tree.cpp)
add_library(qdstar::gravity ALIAS qdstar_gravity)
target_include_directories(qdstar_gravity PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_gravity PRIVATE qdstar::warnings OpenMP::OpenMP_CXX PUBLIC qdstar::options qdstar::sph)
