add_library(qdstar_gravity STATIC build.cpp tree.cpp interactions.cpp)
add_library(qdstar::gravity ALIAS qdstar_gravity)
target_include_directories(qdstar_gravity PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_gravity PRIVATE qdstar::warnings OpenMP::OpenMP_CXX PUBLIC qdstar::options qdstar::sph)
# The interaction loops vectorise only with sqrt free of errno (its arguments are never negative) and
# selects free of floating-point traps (the code never enables traps); IEEE results are unchanged.
set_source_files_properties(interactions.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
