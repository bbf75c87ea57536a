add_library(qdstar_sim STATIC run.cpp bodies.cpp settle.cpp collision.cpp gravity_phase.cpp remnant_history.cpp
            search.cpp sphere.cpp evrard.cpp)
add_library(qdstar::sim ALIAS qdstar_sim)
add_library(qdstar::engine ALIAS qdstar_sim)
target_include_directories(qdstar_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_sim PRIVATE qdstar::warnings OpenMP::OpenMP_CXX PUBLIC qdstar::options qdstar::results qdstar::scene qdstar::sph qdstar::eos qdstar::riemann qdstar::gravity qdstar::analysis)
