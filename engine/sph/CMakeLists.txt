# Header-only physics kernels and particle loops (templates on the dimension).
add_library(qdstar_sph INTERFACE)
add_library(qdstar::sph ALIAS qdstar_sph)
target_include_directories(qdstar_sph INTERFACE ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_sph INTERFACE qdstar::core qdstar::neighbors qdstar::eos qdstar::riemann)
