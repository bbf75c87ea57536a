find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(qdstar_analysis STATIC exact.cpp evrard_reference.cpp remnant.cpp line_fit.cpp qdstar_search.cpp qdstar_curve.cpp
            scaling.cpp)
add_library(qdstar::analysis ALIAS qdstar_analysis)
target_include_directories(qdstar_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_analysis PRIVATE qdstar::warnings Eigen3::Eigen
                      PUBLIC qdstar::options qdstar::riemann qdstar::gravity qdstar::neighbors qdstar::core)
