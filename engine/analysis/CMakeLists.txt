add_library(qdstar_analysis STATIC exact.cpp evrard_reference.cpp remnant.cpp qdstar_search.cpp scaling.cpp)
add_library(qdstar::analysis ALIAS qdstar_analysis)
target_include_directories(qdstar_analysis PUBLIC ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_analysis PRIVATE qdstar::warnings
                      PUBLIC qdstar::options qdstar::riemann qdstar::gravity qdstar::neighbors qdstar::core)
