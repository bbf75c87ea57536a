add_library(qdstar_riemann STATIC riemann.cpp)
add_library(qdstar::riemann ALIAS qdstar_riemann)
target_include_directories(qdstar_riemann PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_riemann PRIVATE qdstar::warnings PUBLIC qdstar::options)
