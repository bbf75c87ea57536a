add_library(qdstar_eos STATIC eos.cpp hugoniot.cpp)
add_library(qdstar::eos ALIAS qdstar_eos)
target_include_directories(qdstar_eos PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_eos PRIVATE qdstar::warnings PUBLIC qdstar::options qdstar::core)
