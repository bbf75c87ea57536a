# Header-only physics kernels and particle loops (templates on the dimension).
add_library(qdstar_sph INTERFACE)
add_library(qdstar::sph ALIAS qdstar_sph)
target_include_directories(qdstar_sph INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_sph INTERFACE qdstar::core qdstar::neighbors qdstar::eos qdstar::riemann)
