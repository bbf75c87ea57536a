add_library(qdstar_eos STATIC eos.cpp hugoniot.cpp)
add_library(qdstar::eos ALIAS qdstar_eos)
target_include_directories(qdstar_eos PUBLIC ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_eos PRIVATE qdstar::warnings PUBLIC qdstar::options)
