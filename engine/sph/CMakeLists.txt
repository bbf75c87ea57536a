# Physics kernels and particle loops (templates on the dimension, header-only), and the vectorised
# inner sums that the loops call (kernel_sums.cpp, compiled once with runtime dispatch).
add_library(qdstar_sph STATIC kernel_sums.cpp gsph_block.cpp sph_block.cpp)
add_library(qdstar::sph ALIAS qdstar_sph)
target_include_directories(qdstar_sph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_sph PRIVATE qdstar::warnings OpenMP::OpenMP_CXX
                      PUBLIC qdstar::options qdstar::core qdstar::neighbors qdstar::eos qdstar::riemann)
# The sums vectorise only with sqrt free of errno (its arguments are never negative) and selects free
# of floating-point traps (the code never enables traps); IEEE results are unchanged.
set_source_files_properties(kernel_sums.cpp gsph_block.cpp sph_block.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
