add_library(qdstar_riemann STATIC riemann.cpp)
add_library(qdstar::riemann ALIAS qdstar_riemann)
target_include_directories(qdstar_riemann PUBLIC ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_riemann PRIVATE qdstar::warnings PUBLIC qdstar::options)
